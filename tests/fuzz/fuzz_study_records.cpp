// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for what `study merge` and `study --resume` read from a study folder, fed the
// same bytes: runs.jsonl (study::readRecords: a record per line, a cut last line skipped) and
// study.json (study::studyOfDocument, study::studyGrid). Any bytes either read or fail with a
// morepucks::Error naming the file and line; every record read writes back as the same record, and
// nothing after a refused line is read.
#include <cstdint>
#include <sstream>
#include <string>

#include "morepucks/study/run_record.hpp"
#include "morepucks/study/study.hpp"

#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace morepucks;
  const std::string text = fuzz::text(data, size);
  fuzz::expectOnlyProjectErrors([&] {
    std::istringstream in(text);
    bool cut = false;
    for (const auto& r : study::readRecords(in, "fuzz-runs.jsonl", &cut)) {
      const nlohmann::json once = study::toJson(r);
      fuzz::check(study::toJson(study::recordFromJson(once, "again")) == once);
    }
  });
  fuzz::expectOnlyProjectErrors([&] {
    const auto doc = JsonDocument::parse(text, "fuzz-study.json");
    const nlohmann::json s = study::studyOfDocument(doc);
    fuzz::check(s.is_object());
    (void)study::studyGrid(s, "fuzz-study.json");
  });
  return 0;
}
