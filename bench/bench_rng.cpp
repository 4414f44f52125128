// Per-pixel image noise (cellmate/core/rng.hpp): Rng::normal (Box–Muller over std::mt19937_64, the generator every
// other stream uses) against Rng::fast_normal (Boost.Random's ziggurat over xoshiro256++), one 640×480 frame of
// draws per iteration (ImageNoiseBoxMuller: the old path), and Rng::image_normals (the float ziggurat in bulk that
// the cameras use, ImageNoiseZigguratBulk). The peer is std::normal_distribution over std::mt19937_64
// (implementation-defined, so cellmate cannot use it for determinism, but it is what a user would reach for).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "cellmate/core/rng.hpp"

namespace {

constexpr int kPixels = 640 * 480;

void BM_BoxMuller(benchmark::State& state) {
  cellmate::Rng rng(1);
  std::vector<float> out(kPixels);
  for (auto _ : state) {
    for (float& x : out) x = float(rng.normal(0.0, 0.0015));
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kPixels);
}
BENCHMARK(BM_BoxMuller)->Name("ImageNoiseBoxMuller/640x480/cellmate")->Unit(benchmark::kMillisecond);

void BM_Ziggurat(benchmark::State& state) {
  cellmate::Rng rng(1);
  std::vector<float> out(kPixels);
  for (auto _ : state) {
    for (float& x : out) x = float(rng.fast_normal(0.0, 0.0015));
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kPixels);
}
BENCHMARK(BM_Ziggurat)->Name("ImageNoise/640x480/cellmate")->Unit(benchmark::kMillisecond);

void BM_ImageNormals(benchmark::State& state) {
  cellmate::Rng rng(1);
  std::vector<float> out(kPixels);
  for (auto _ : state) {
    rng.image_normals(out.data(), out.size(), 0.0015f);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kPixels);
}
BENCHMARK(BM_ImageNormals)->Name("ImageNoiseZigguratBulk/640x480/cellmate")->Unit(benchmark::kMillisecond);

void BM_StdNormal(benchmark::State& state) {
  std::mt19937_64 engine(1);
  std::normal_distribution<double> nd(0.0, 0.0015);
  std::vector<float> out(kPixels);
  for (auto _ : state) {
    for (float& x : out) x = float(nd(engine));
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * kPixels);
}
BENCHMARK(BM_StdNormal)->Name("ImageNoise/640x480/std_normal")->Unit(benchmark::kMillisecond);

}  // namespace
