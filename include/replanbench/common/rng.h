// Explicit, seeded randomness: Rng wraps std::mt19937_64 (its sequence is fixed by the
// standard) with distributions written here from the engine's bits, so golden numbers match
// across toolchains. DeriveSeed(run, episode, stream) makes independent streams. Not
// thread-safe: one Rng per thread or stream. No errors.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace replanbench {

// SplitMix64 finaliser: a good 64-bit mixing function.
std::uint64_t Mix64(std::uint64_t x);

// Derives an independent seed for (run seed, episode index, named stream). Adding a stream
// changes no other stream's seed.
std::uint64_t DeriveSeed(std::uint64_t run_seed, std::uint64_t episode, std::string_view stream);

// 64-bit FNV-1a of a string, used to turn stream names into numbers.
std::uint64_t HashString(std::string_view s);

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  std::uint64_t NextU64() { return engine_(); }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n), n > 0, without modulo bias.
  std::uint64_t UniformInt(std::uint64_t n);
  // Standard normal by Box-Muller (no cached second value, so the stream is simple).
  double Normal();
  double Normal(double mean, double sd) { return mean + sd * Normal(); }
  // Bernoulli trial with probability p.
  bool Bernoulli(double p) { return Uniform() < p; }
  // Log-normal with the given median and log-space sigma.
  double LogNormal(double median, double sigma);
  // The engine's whole state as text (the standard's operator<<): equal texts, equal streams.
  std::string StateText() const;
  // Fisher-Yates shuffle.
  template <class T>
  void Shuffle(std::vector<T>& v) {
    for (std::size_t i = v.size(); i > 1; --i) {
      std::size_t j = static_cast<std::size_t>(UniformInt(i));
      std::swap(v[i - 1], v[j]);
    }
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace replanbench
