// The corpus replay (ctest fuzz.CorpusReplay): every stored input of every fuzz target, and every
// crash ever found (minimised), fed through the same target function as the fuzzer calls, without
// libFuzzer. Usage: fuzz_replay DIR... ; each DIR holds one folder per target (tests/fuzz/corpus/,
// tests/fuzz/crashes/). A target folder of the first DIR that is missing or empty is an error.
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <unistd.h>

#include "targets.hpp"

namespace fs = std::filesystem;

namespace {

char current[4096] = "";

extern "C" void on_abort(int) {
  const char prefix[] = "fuzz_replay: the input that failed: ";
  [[maybe_unused]] ssize_t w = ::write(STDERR_FILENO, prefix, sizeof prefix - 1);
  w = ::write(STDERR_FILENO, current, std::strlen(current));
  w = ::write(STDERR_FILENO, "\n", 1);
  std::signal(SIGABRT, SIG_DFL);
  std::raise(SIGABRT);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: fuzz_replay CORPUS_DIR [CRASH_DIR...]\n");
    return 2;
  }
  std::signal(SIGABRT, on_abort);
  std::size_t total = 0;
  for (int a = 1; a < argc; ++a) {
    for (std::size_t k = 0; k < smctune::fuzz::kTargetCount; ++k) {
      const smctune::fuzz::NamedTarget& t = smctune::fuzz::kTargets[k];
      const fs::path dir = fs::path(argv[a]) / t.name;
      std::vector<fs::path> files;
      if (fs::is_directory(dir))
        for (const fs::directory_entry& e : fs::directory_iterator(dir))
          if (e.is_regular_file()) files.push_back(e.path());
      if (a == 1 && files.empty()) {
        std::fprintf(stderr, "fuzz_replay: no corpus for target %s in %s\n", t.name, dir.c_str());
        return 1;
      }
      std::sort(files.begin(), files.end());
      for (const fs::path& f : files) {
        std::snprintf(current, sizeof current, "%s", f.c_str());
        std::ifstream in(f, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        t.run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
      }
      if (!files.empty()) std::printf("%-18s %5zu inputs from %s\n", t.name, files.size(), argv[a]);
      total += files.size();
    }
  }
  std::printf("fuzz_replay: %zu inputs, every one accepted or rejected with a one-line message naming its file\n", total);
  return 0;
}
