// A small, portable pseudo-random generator: the same numbers on every compiler and
// machine (unlike the distributions of <random>, whose output is implementation-defined).
#pragma once

#include <cstdint>
#include <stdexcept>

namespace vibroshear {

// splitmix64 step (Steele, Lea & Flood 2014): used to seed and to mix identities.
constexpr std::uint64_t splitmix64(std::uint64_t& state) {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// The splitmix64 output for state x (state x advanced once): mixes an identity or a
// seed into a well-spread 64-bit value. mix64(0) = 0xe220a8397b1dcdaf.
constexpr std::uint64_t mix64(std::uint64_t x) { return splitmix64(x); }

// xoshiro256** (Blackman & Vigna 2018), its state filled by splitmix64 from the seed.
// Uniforms and integers are derived with integer arithmetic only, so they do not
// depend on a standard library's distributions.
class Random {
public:
    explicit Random(std::uint64_t seed) {
        for (auto& word : s_) word = splitmix64(seed);
    }
    std::uint64_t next() {
        const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
        const std::uint64_t t = s_[1] << 17;
        s_[2] ^= s_[0];
        s_[3] ^= s_[1];
        s_[1] ^= s_[2];
        s_[0] ^= s_[3];
        s_[2] ^= t;
        s_[3] = rotl(s_[3], 45);
        return result;
    }
    // Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    // Uniform in [0, n), unbiased: the lowest (2^64 mod n) outputs are rejected. n > 0.
    std::uint64_t uniform_index(std::uint64_t n) {
        if (n == 0) throw std::invalid_argument("uniform_index: n is 0 (empty range)");
        const std::uint64_t threshold = (0 - n) % n;
        std::uint64_t r = next();
        while (r < threshold) r = next();
        return r % n;
    }

private:
    static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::uint64_t s_[4];
};

}  // namespace vibroshear
