/// \file fuzz_case_loader.cpp
/// \brief libFuzzer target: the case loader on arbitrary bytes.
///
/// Properties checked on every input (any violation aborts, and libFuzzer keeps the input):
///  - it never crashes, hangs or reads out of bounds (AddressSanitizer, UBSan);
///  - a rejected case comes with at least one message, each naming the file;
///  - an accepted case survives its own resolved form: to_yaml -> load -> the same to_yaml.
#include <cpm/case/case_loader.hpp>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size)
{
  const std::string text(reinterpret_cast<const char *>(data), size);
  const auto r = cpm::casefile::load_case_text(text, "fuzz.yaml", {});
  if (!r.ok) {
    if (r.errors.empty()) {
      std::fprintf(stderr, "rejected without a message\n");
      std::abort();
    }
    for (const auto &e : r.errors)
      if (e.find("fuzz.yaml") == std::string::npos) {
        std::fprintf(stderr, "a message does not name the file: %s\n", e.c_str());
        std::abort();
      }
    return 0;
  }
  const std::string resolved = cpm::casefile::to_yaml(r.spec);
  const auto again = cpm::casefile::load_case_text(resolved, "fuzz.yaml", {}); // the same name: the header comment names it
  if (!again.ok) {
    std::fprintf(stderr, "the resolved case does not load again:\n%s\n", resolved.c_str());
    for (const auto &e : again.errors) std::fprintf(stderr, "  %s\n", e.c_str());
    std::abort();
  }
  if (cpm::casefile::to_yaml(again.spec) != resolved) {
    std::fprintf(stderr, "the resolved case changes when loaded again:\n%s\n---\n%s\n", resolved.c_str(), cpm::casefile::to_yaml(again.spec).c_str());
    std::abort();
  }
  return 0;
}
