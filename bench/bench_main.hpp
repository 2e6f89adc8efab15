#pragma once
// The main() of the plain benchmark programs: a note on Debian's libbenchmark, then the benchmarks.
#include <benchmark/benchmark.h>

#include <cstdio>

inline int run_benchmarks(int argc, char** argv) {
  std::printf("note: Debian's libbenchmark reports \"Library was built as DEBUG\"; that concerns the "
              "benchmark library itself, not this Release build, and is harmless.\n");
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
