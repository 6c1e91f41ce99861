// Sample points on the unit square, one set per patch.
//
// Hammersley (the paper, Eq. 3): x_i = (i + 1/2)/n, y_i = reverse_bits(i) / 2^32. The half
// offset in x turns Eq. 3's left Riemann sum in x into the midpoint rule (error O(1/n^2)
// instead of O(1/n) for smooth integrands); y is the van der Corput radical inverse exactly.
// Random: independent uniform points from a counter-based hash of (seed, patch, i).
// Jittered: one uniform point in each cell of a stratified rows x cols grid, n = rows*cols
// rounded down, also from the hash.
// All three are pure functions of (patch, i): any thread may compute any sample.
#pragma once

#include <cstdint>

#include "caustic/base/config.h"

namespace caustic {

enum class Sampler : int { Hammersley = 0, Random = 1, Jittered = 2 };

CAUSTIC_CPU_GPU inline std::uint32_t reverseBits32(std::uint32_t v) {
#if CAUSTIC_IS_GPU_CODE
    return __brev(v);
#else
    v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
    v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
    v = ((v >> 4) & 0x0F0F0F0Fu) | ((v & 0x0F0F0F0Fu) << 4);
    v = ((v >> 8) & 0x00FF00FFu) | ((v & 0x00FF00FFu) << 8);
    return (v >> 16) | (v << 16);
#endif
}

// Van der Corput radical inverse in base 2, in [0, 1).
CAUSTIC_CPU_GPU inline float radicalInverse2(std::uint32_t i) {
    return static_cast<float>(reverseBits32(i)) * 2.3283064365386963e-10f;  // 2^-32
}

// A 32-bit avalanche hash (lowbias32, after Wellons): the counter-based random source.
CAUSTIC_CPU_GPU inline std::uint32_t hash32(std::uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

CAUSTIC_CPU_GPU inline float hashToUnit(std::uint32_t h) {
    return static_cast<float>(h >> 8) * 5.9604644775390625e-8f;  // 24 bits -> [0, 1)
}

struct SamplePoint {
    float u, v;
};

// The sampler description that travels to the device.
struct SamplerParams {
    Sampler kind = Sampler::Hammersley;
    int samplesPerPatch = 2048;
    std::uint32_t seed = 0;
    int jitterCols = 0, jitterRows = 0;  // derived for Jittered (cols*rows <= samplesPerPatch)
    // Cranley-Patterson rotation of the Hammersley set (u + shiftU, v + shiftV, mod 1): a
    // randomised QMC pattern with the same stratification. 0, 0: the plain set.
    float shiftU = 0, shiftV = 0;
};

// The pattern of re-randomisation `sampleSeed` (0: the base pattern itself): a rotation for
// Hammersley, a derived seed for random and jittered.
inline SamplerParams reseeded(const SamplerParams& base, std::uint32_t sampleSeed) {
    SamplerParams p = base;
    if (sampleSeed == 0) return p;
    p.shiftU = hashToUnit(hash32(sampleSeed * 0x9E3779B9u + 1u));
    p.shiftV = hashToUnit(hash32(sampleSeed * 0x85EBCA6Bu + 2u));
    p.seed = base.seed ^ hash32(sampleSeed * 0xC2B2AE35u + 3u);
    return p;
}

// frac for values in [0, 2): the rotation wraps once at most.
CAUSTIC_CPU_GPU inline float wrapUnit(float x) {
    return x >= 1.0f ? x - 1.0f : x;
}

// Chooses a near-square stratification for the jittered sampler.
inline SamplerParams makeSamplerParams(Sampler kind, int samplesPerPatch, std::uint32_t seed) {
    SamplerParams p;
    p.kind = kind;
    p.samplesPerPatch = samplesPerPatch;
    p.seed = seed;
    if (kind == Sampler::Jittered) {
        int cols = 1;
        while ((cols + 1) * (cols + 1) <= samplesPerPatch) ++cols;
        p.jitterCols = cols;
        p.jitterRows = samplesPerPatch / cols;
        p.samplesPerPatch = p.jitterCols * p.jitterRows;
    }
    return p;
}

CAUSTIC_CPU_GPU inline SamplePoint samplePoint(const SamplerParams& p, int patch, int i) {
    const float invN = 1.0f / static_cast<float>(p.samplesPerPatch);
    switch (p.kind) {
        case Sampler::Random: {
            const std::uint32_t key = hash32(
                p.seed ^ hash32(static_cast<std::uint32_t>(patch) * 0x9E3779B9u + 0x632BE5ABu));
            const std::uint32_t h0 = hash32(key + 2u * static_cast<std::uint32_t>(i));
            const std::uint32_t h1 = hash32(key + 2u * static_cast<std::uint32_t>(i) + 1u);
            return {hashToUnit(h0), hashToUnit(h1)};
        }
        case Sampler::Jittered: {
            const int cx = i % p.jitterCols, cy = i / p.jitterCols;
            const std::uint32_t key = hash32(
                p.seed ^ hash32(static_cast<std::uint32_t>(patch) * 0x85EBCA6Bu + 0xC2B2AE35u));
            const std::uint32_t h0 = hash32(key + 2u * static_cast<std::uint32_t>(i));
            const std::uint32_t h1 = hash32(key + 2u * static_cast<std::uint32_t>(i) + 1u);
            return {(static_cast<float>(cx) + hashToUnit(h0)) / static_cast<float>(p.jitterCols),
                    (static_cast<float>(cy) + hashToUnit(h1)) / static_cast<float>(p.jitterRows)};
        }
        case Sampler::Hammersley:
        default:
            return {wrapUnit((static_cast<float>(i) + 0.5f) * invN + p.shiftU),
                    wrapUnit(radicalInverse2(static_cast<std::uint32_t>(i)) + p.shiftV)};
    }
}

}  // namespace caustic
