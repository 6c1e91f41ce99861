// Device half of Renderer::jacobianGram: central differences of rendered images into the
// columns of J, then J^T J. Plain double arithmetic in a fixed order (no atomics): the same
// bits on every run.
#pragma once

#include <cuda_runtime.h>

namespace caustic::cuda {

// j[k * pixels + q] = (irradiance[2k][q] - irradiance[2k+1][q]) / (2h), k < pairs.
__global__ void centralDifferences(const double* __restrict__ irradiance, int pairs,
                                   long long pixels, double twoH, double* __restrict__ j) {
    const long long n = static_cast<long long>(pairs) * pixels;
    for (long long i = blockIdx.x * static_cast<long long>(blockDim.x) + threadIdx.x; i < n;
         i += static_cast<long long>(gridDim.x) * blockDim.x) {
        const long long k = i / pixels, q = i - k * pixels;
        j[i] = (irradiance[(2 * k) * pixels + q] - irradiance[(2 * k + 1) * pixels + q]) / twoH;
    }
}

constexpr int kGramTile = 16;

// g = scale * J^T J for J of `rows` x `cols`, column-major (a column is contiguous); g is
// cols x cols. Blocks of kGramTile^2 threads, grid (tiles, tiles); blocks below the diagonal
// return and their mirror image writes both halves.
__global__ void gram(const double* __restrict__ j, long long rows, int cols, double scale,
                     double* __restrict__ g) {
    if (blockIdx.y > blockIdx.x) return;
    __shared__ double a[kGramTile][kGramTile + 1], b[kGramTile][kGramTile + 1];
    const int tx = threadIdx.x, ty = threadIdx.y;
    const int ca = blockIdx.y * kGramTile + ty;  // the J column this thread loads into a
    const int cb = blockIdx.x * kGramTile + ty;  // ... and into b
    double acc = 0;
    for (long long k0 = 0; k0 < rows; k0 += kGramTile) {
        const long long k = k0 + tx;  // consecutive threads, consecutive pixels: coalesced
        a[ty][tx] = k < rows && ca < cols ? j[ca * rows + k] : 0.0;
        b[ty][tx] = k < rows && cb < cols ? j[cb * rows + k] : 0.0;
        __syncthreads();
#pragma unroll
        for (int kk = 0; kk < kGramTile; ++kk) acc = fma(a[ty][kk], b[tx][kk], acc);
        __syncthreads();
    }
    const int r = blockIdx.y * kGramTile + ty, c = blockIdx.x * kGramTile + tx;
    if (r < cols && c < cols) {
        g[static_cast<long long>(r) * cols + c] = scale * acc;
        if (blockIdx.x != blockIdx.y) g[static_cast<long long>(c) * cols + r] = scale * acc;
    }
}

}  // namespace caustic::cuda
