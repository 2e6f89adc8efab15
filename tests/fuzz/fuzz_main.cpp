// libFuzzer entry point of one target (tests/fuzz/targets.hpp), chosen at build time by
// SMCTUNE_FUZZ_TARGET (its name, e.g. "experiment"). Built by .ci/fuzz with clang and
// -fsanitize=fuzzer,address,undefined.
#include <cstdio>
#include <cstdlib>

#include "targets.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const smctune::fuzz::NamedTarget* target = [] {
    const smctune::fuzz::NamedTarget* t = smctune::fuzz::find_target(SMCTUNE_FUZZ_TARGET);
    if (!t) {
      std::fprintf(stderr, "fuzz: no target named %s\n", SMCTUNE_FUZZ_TARGET);
      std::abort();
    }
    return t;
  }();
  target->run(data, size);
  return 0;
}
