// The comparison filter F = D B (image_ops.h, GaussianFilter) and its transpose on the device,
// for the fit's products that stay there (cuda_derivatives.cu): the residual F I - F T, J^T F^T w
// and the normal product J^T F^T F J v. Each output value is the
// host loops' sum, term for term in the host's order (no FMA contraction, core/cuda's
// --fmad=false), so the device gives GaussianFilter::apply's and applyTranspose's bits. One
// thread per output value; a pass costs (values) x (2r + 1) multiply-adds, so a wide blur on a
// coarse comparison grid (D keeps every sigma/2 pixels) costs about what a narrow one does.
#pragma once

#include <cuda_runtime.h>

namespace caustic::cuda {

struct FilterLaunch {
    int width, height;  // the image
    int outWidth, outHeight;
    int radius;             // r: 2r+1 weights
    int step;               // D's step
    const double* weights;  // 2r+1
    const int* columns;     // outWidth: the kept columns
    const int* rows;        // outHeight: the kept rows
};

// tmp (height x outWidth) = the x pass of apply: every row at the kept columns.
__global__ void filterAlongX(const FilterLaunch f, const double* in, double* tmp) {
    const long long n = static_cast<long long>(f.height) * f.outWidth;
    for (long long k = blockIdx.x * static_cast<long long>(blockDim.x) + threadIdx.x; k < n;
         k += static_cast<long long>(gridDim.x) * blockDim.x) {
        const int y = static_cast<int>(k / f.outWidth), c = static_cast<int>(k % f.outWidth);
        const int x = f.columns[c], r = f.radius;
        const int i0 = max(-r, -x), i1 = min(r, f.width - 1 - x);
        const double* row = in + static_cast<long long>(y) * f.width;
        double acc = 0;
        for (int i = i0; i <= i1; ++i) acc += f.weights[i + r] * row[x + i];
        tmp[k] = acc;
    }
}

// out (outHeight x outWidth) = the y pass of apply at the kept rows.
__global__ void filterAlongY(const FilterLaunch f, const double* tmp, double* out) {
    const long long n = static_cast<long long>(f.outHeight) * f.outWidth;
    for (long long k = blockIdx.x * static_cast<long long>(blockDim.x) + threadIdx.x; k < n;
         k += static_cast<long long>(gridDim.x) * blockDim.x) {
        const int j = static_cast<int>(k / f.outWidth), c = static_cast<int>(k % f.outWidth);
        const int y = f.rows[j], r = f.radius;
        const int i0 = max(-r, -y), i1 = min(r, f.height - 1 - y);
        double acc = 0;
        for (int i = i0; i <= i1; ++i)
            acc += f.weights[i + r] * tmp[static_cast<long long>(y + i) * f.outWidth + c];
        out[k] = acc;
    }
}

// tmp (height x outWidth) = the y pass of applyTranspose: every row gathers the kept rows
// within the kernel's reach, in row order.
__global__ void filterTransposeAlongY(const FilterLaunch f, const double* in, double* tmp) {
    const long long n = static_cast<long long>(f.height) * f.outWidth;
    for (long long k = blockIdx.x * static_cast<long long>(blockDim.x) + threadIdx.x; k < n;
         k += static_cast<long long>(gridDim.x) * blockDim.x) {
        const int y = static_cast<int>(k / f.outWidth), c = static_cast<int>(k % f.outWidth);
        const int r = f.radius, s = f.step;
        const int j0 = max(0, (y - r - s) / s), j1 = min(f.outHeight - 1, (y + r) / s + 1);
        double acc = 0;
        for (int j = j0; j <= j1; ++j) {
            const int d = y - f.rows[j];
            if (d < -r || d > r) continue;
            acc += f.weights[d + r] * in[static_cast<long long>(j) * f.outWidth + c];
        }
        tmp[k] = acc;
    }
}

// out (height x width) = the x pass of applyTranspose: the host scatters each kept column
// over its reach in column order; here each pixel gathers those columns in the same order.
__global__ void filterTransposeAlongX(const FilterLaunch f, const double* tmp, double* out) {
    const long long n = static_cast<long long>(f.height) * f.width;
    for (long long k = blockIdx.x * static_cast<long long>(blockDim.x) + threadIdx.x; k < n;
         k += static_cast<long long>(gridDim.x) * blockDim.x) {
        const int y = static_cast<int>(k / f.width), x = static_cast<int>(k % f.width);
        const int r = f.radius, s = f.step;
        const int c0 = max(0, (x - r - s) / s), c1 = min(f.outWidth - 1, (x + r) / s + 1);
        const double* t = tmp + static_cast<long long>(y) * f.outWidth;
        double acc = 0;
        for (int c = c0; c <= c1; ++c) {
            const int i = x - f.columns[c];
            if (i < -r || i > r) continue;
            acc += f.weights[i + r] * t[c];
        }
        out[k] = acc;
    }
}

// a[k] -= b[k]: the fit's residual, filtered image minus filtered target.
__global__ void subtractInPlace(double* a, const double* b, long long n) {
    for (long long k = blockIdx.x * static_cast<long long>(blockDim.x) + threadIdx.x; k < n;
         k += static_cast<long long>(gridDim.x) * blockDim.x)
        a[k] -= b[k];
}

}  // namespace caustic::cuda
