// The corpus of broken manifests (tests/data/manifests/broken/): every file is refused and the
// message names the pointer listed in expected_pointers.json (semantic and schema failures alike;
// tests/schema/test_schema.py checks the same corpus against the JSON Schema).
#include <gtest/gtest.h>

#include <set>

#include "config_test_util.hpp"

namespace spoutdem::config::test {
namespace {

std::filesystem::path broken_dir() {
  return manifests_dir() / "broken";
}

Json expected_pointers() {
  return Json::parse(testutil::read_file(broken_dir() / "expected_pointers.json"));
}

TEST(Corpus, EveryFileIsListedAndEveryListedFileExists) {
  const Json expected = expected_pointers();
  std::set<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(broken_dir()))
    if (e.path().filename() != "expected_pointers.json") files.insert(e.path().filename());
  std::set<std::string> listed;
  for (const auto& [name, entry] : expected.items()) listed.insert(name);
  EXPECT_EQ(files, listed);
  EXPECT_GE(files.size(), 20u);
}

TEST(Corpus, EveryBrokenManifestIsRefusedNamingItsPointer) {
  const Json expected = expected_pointers();
  int semantic = 0;
  for (const auto& [name, entry] : expected.items()) {
    SCOPED_TRACE(name + " (" + entry.value("note", "") + ")");
    const std::string pointer = entry.at("pointer").get<std::string>();
    semantic += entry.value("semantic", false) ? 1 : 0;
    const std::filesystem::path file = broken_dir() / name;
    try {
      load_manifest(file);
      ADD_FAILURE() << "accepted";
    } catch (const ManifestError& e) {
      EXPECT_TRUE(names(e.issues(), pointer)) << "expected " << pointer << ", got\n"
                                              << describe(e.issues());
      // The message itself names it, as "<source>: <pointer>: ..." on a line of its own.
      const std::string shown = pointer.empty() ? "(document)" : pointer;
      EXPECT_NE(std::string(e.what()).find(file.string() + ": " + shown + ":"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_GE(semantic, 5) << "the corpus covers the cross-field checks too";
}

TEST(Corpus, NonUtf8FileReallyHoldsALatin1Byte) {
  // Guards the corpus against an editor silently re-encoding the file as UTF-8.
  const std::string bytes = testutil::read_file(broken_dir() / "non-utf8.json");
  EXPECT_NE(bytes.find("caf\xe9\""), std::string::npos);
}

}  // namespace
}  // namespace spoutdem::config::test
