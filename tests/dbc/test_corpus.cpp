// Every DBC file of the external corpus (opendbc, cantools) parses in tolerant mode; the
// files with findings are listed in the test output (see tests/dbc/README.md for the odd ones).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "flyshift/dbc/cpp_generator.hpp"
#include "flyshift/dbc/lint.hpp"
#include "flyshift/dbc/parser.hpp"

namespace flyshift::dbc {
namespace {

std::vector<std::filesystem::path> corpus_files() {
  std::vector<std::filesystem::path> files;
  const std::filesystem::path root(FLYSHIFT_DBC_CORPUS_DIR);
  std::error_code error;
  if (!std::filesystem::is_directory(root, error)) return files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root, error)) {
    if (entry.is_regular_file() && entry.path().extension() == ".dbc")
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(DbcCorpus, EveryFileParsesInTolerantMode) {
  const auto files = corpus_files();
  if (files.empty()) GTEST_SKIP() << "no corpus at " << FLYSHIFT_DBC_CORPUS_DIR;
  EXPECT_GE(files.size(), 200U);
  std::size_t messages = 0;
  std::size_t signals = 0;
  std::size_t files_with_findings = 0;
  for (const auto& file : files) {
    const ParseResult result = parse_dbc_file(file.string(), ParseMode::tolerant);
    EXPECT_TRUE(result.ok) << file;
    if (!result.diagnostics.empty()) {
      ++files_with_findings;
      std::cout << file.filename().string() << ": " << result.diagnostics.size()
                << " findings, first: "
                << format_diagnostic(file.filename().string(), result.diagnostics.front()) << '\n';
    }
    messages += result.database.messages.size();
    for (const auto& m : result.database.messages)
      signals += m.signals.size();
  }
  std::cout << files.size() << " files, " << messages << " messages, " << signals << " signals; "
            << files_with_findings << " files with parser findings\n";
  EXPECT_GT(messages, 5000U);
}

TEST(DbcCorpus, KnownOddFilesAreRecognised) {
  const std::filesystem::path root(FLYSHIFT_DBC_CORPUS_DIR);
  if (!std::filesystem::is_directory(root)) GTEST_SKIP() << "no corpus";
  const ParseResult cp1252 =
      parse_dbc_file((root / "cantools/cp1252.dbc").string(), ParseMode::tolerant);
  EXPECT_TRUE(cp1252.ok);
  EXPECT_EQ(cp1252.encoding, SourceEncoding::cp1252);
  const ParseResult bad_length =
      parse_dbc_file((root / "cantools/bad_message_length.dbc").string(), ParseMode::tolerant);
  ASSERT_TRUE(bad_length.ok);
  const auto findings = lint_database(bad_length.database);
  EXPECT_TRUE(std::any_of(findings.begin(), findings.end(),
                          [](const Diagnostic& d) { return d.code == "signal-beyond-length"; }));
}

TEST(DbcCorpus, GeneratorHandlesEveryFileOrSaysWhyNot) {
  const auto files = corpus_files();
  if (files.empty()) GTEST_SKIP() << "no corpus";
  std::size_t generated = 0;
  for (const auto& file : files) {
    const ParseResult parsed = parse_dbc_file(file.string(), ParseMode::tolerant);
    const auto header = generate_cpp_header(parsed.database, GeneratorOptions{});
    if (header.ok) {
      ++generated;
      continue;
    }
    ASSERT_FALSE(header.diagnostics.empty()) << file;
    const std::string& why = header.diagnostics.front().message;
    EXPECT_TRUE(why.find("extended multiplexing") != std::string::npos ||
                why.find("does not fit") != std::string::npos ||
                why.find("wrong length") != std::string::npos)
        << file << ": " << why;
  }
  std::cout << generated << " of " << files.size() << " corpus files generate C++\n";
  EXPECT_GT(generated, files.size() * 3 / 4);
}

}  // namespace
}  // namespace flyshift::dbc
