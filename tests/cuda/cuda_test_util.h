// What the CUDA test files share: skipping cleanly on a machine without a device.
#pragma once

#include <gtest/gtest.h>

#include "caustic/cuda_device.h"

#define SKIP_WITHOUT_GPU()                                                            \
    do {                                                                              \
        if (!::caustic::cudaDeviceAvailable())                                        \
            GTEST_SKIP() << "no CUDA device: " << ::caustic::queryCudaDevice().error; \
    } while (0)
