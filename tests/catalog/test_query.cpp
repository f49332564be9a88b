// query_readonly (the `query` command's engine): read-only enforcement, SQL errors, one statement,
// value types; and the three output formats, exactly.
#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>

#include "event_source.hpp"
#include "spoutdem/catalog/catalog.hpp"
#include "spoutdem/core/error.hpp"
#include "testutil/testutil.hpp"

namespace spoutdem::catalog {
namespace {

using testing::bits;
using testing::make_event;
using testutil::TempDir;

class Query : public ::testing::Test {
 protected:
  void SetUp() override {
    Catalog cat(file_);
    cat.submit_job("a", R"({"id":"a"})", "sha", 1.0);
    std::vector<GrowthEventRow> rows;
    for (std::uint64_t i = 0; i < 20; ++i) rows.push_back(make_event(i));
    cat.append("a", rows, {});
  }

  /// The InputError message of a query that must fail.
  std::string refusal(const std::string& sql) {
    try {
      query_readonly(file_, sql);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError for: " << sql;
    return {};
  }

  TempDir dir_{"catalog-query"};
  std::filesystem::path file_ = Catalog::default_path(dir_.path());
};

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST_F(Query, ReadsRowsWithTheirTypes) {
  const auto r =
      query_readonly(file_, "SELECT 1 AS i, 2.5 AS d, 'x' AS t, NULL AS n, x'0aff' AS b");
  EXPECT_EQ(r.columns, (std::vector<std::string>{"i", "d", "t", "n", "b"}));
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_EQ(std::get<std::int64_t>(r.rows[0][0]), 1);
  EXPECT_EQ(std::get<double>(r.rows[0][1]), 2.5);
  EXPECT_EQ(std::get<std::string>(r.rows[0][2]), "x");
  EXPECT_TRUE(std::holds_alternative<std::monostate>(r.rows[0][3]));
  EXPECT_EQ(std::get<std::string>(r.rows[0][4]), "X'0AFF'");

  const auto jobs = query_readonly(file_, "SELECT job_id, state FROM jobs");
  ASSERT_EQ(jobs.rows.size(), 1u);
  EXPECT_EQ(std::get<std::string>(jobs.rows[0][1]), "queued");
}

TEST_F(Query, DoublesRoundTripExactlyThroughTheTableAndTheFormats) {
  const auto r = query_readonly(
      file_, "SELECT event_id, x_m, vz_m_s, droplet_mass_kg FROM growth_events ORDER BY event_id");
  ASSERT_EQ(r.rows.size(), 20u);
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const GrowthEventRow e = make_event(i);
    EXPECT_EQ(bits(std::get<double>(r.rows[i][1])), bits(e.x_m)) << i;
    EXPECT_EQ(bits(std::get<double>(r.rows[i][2])), bits(e.vz_m_s)) << i;
    EXPECT_EQ(bits(std::get<double>(r.rows[i][3])), bits(e.droplet_mass_kg)) << i;
  }
  // Every double printed by CSV (shortest form) and JSON (17 digits) parses back to its bits.
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const double x = std::get<double>(r.rows[i][1]);
    QueryResult one{{"x"}, {{x}}};
    const std::string csv = format_csv(one);
    const std::string csv_field = csv.substr(2, csv.size() - 3);  // "x\n<field>\n"
    EXPECT_EQ(bits(std::strtod(csv_field.c_str(), nullptr)), bits(x)) << csv;
    const std::string json = format_json(one);
    const auto colon = json.find(": ");
    EXPECT_EQ(bits(std::strtod(json.c_str() + colon + 2, nullptr)), bits(x)) << json;
  }
}

TEST_F(Query, WriteStatementsAreRefused) {
  const std::vector<std::string> writes = {
      // NOLINTNEXTLINE(bugprone-suspicious-missing-comma): one statement over two literals
      "INSERT INTO jobs(job_id, manifest_json, manifest_sha256, state, submitted_at, updated_at, "
      "end_time_s) VALUES('b', '{}', 's', 'queued', 'now', 'now', 1)",
      "UPDATE jobs SET state = 'done'",
      "DELETE FROM growth_events",
      "REPLACE INTO schema_info VALUES('schema_version', '2')",
      "DROP TABLE growth_events",
      "CREATE TABLE t(x)",
      "CREATE TEMP TABLE t(x)",
      "CREATE INDEX i ON jobs(state)",
      "ALTER TABLE jobs ADD COLUMN y",
      "ATTACH ':memory:' AS m",
      "ATTACH '" + (dir_.path() / "other.sqlite").string() + "' AS o",
      "DETACH main",
      "PRAGMA user_version = 5",
      "PRAGMA journal_mode = DELETE",
      "PRAGMA foreign_keys = OFF",
      "VACUUM",
      "VACUUM INTO '" + (dir_.path() / "copy.sqlite").string() + "'",
      "REINDEX",
      "ANALYZE",
      "WITH x AS (SELECT 1) DELETE FROM jobs",
  };
  for (const auto& sql : writes) {
    const std::string msg = refusal(sql);
    EXPECT_TRUE(contains(msg, "write statements are refused")) << sql << " -> " << msg;
  }
  // Nothing changed, and no file was made.
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "other.sqlite"));
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "copy.sqlite"));
  Catalog cat(file_);
  EXPECT_EQ(cat.jobs().size(), 1u);
  EXPECT_EQ(cat.job("a")->state, JobState::queued);
  EXPECT_EQ(cat.count_growth_events("a"), 20u);
  EXPECT_EQ(std::get<std::int64_t>(query_readonly(file_, "PRAGMA user_version").rows.at(0).at(0)),
            0);
}

TEST_F(Query, ReadingPragmasAndSchemaQueriesWork) {
  const auto info = query_readonly(file_, "PRAGMA table_info(growth_events)");
  EXPECT_EQ(info.rows.size(), 15u);
  const auto cols =
      query_readonly(file_, "SELECT name FROM pragma_table_info('psd_samples') ORDER BY cid");
  EXPECT_EQ(cols.rows.size(), 11u);  // with bed_pressure_drop_Pa (schema 3)
  EXPECT_EQ(query_readonly(file_,
                           "EXPLAIN QUERY PLAN SELECT * FROM growth_events "
                           "WHERE job_id = 'a' AND particle_id = 3")
                .columns.size(),
            4u);
}

TEST_F(Query, SqlErrorsNameSqlitesMessage) {
  EXPECT_TRUE(contains(refusal("SELEC 1"), "syntax error"));
  EXPECT_TRUE(contains(refusal("SELECT * FROM nope"), "no such table: nope"));
  EXPECT_TRUE(contains(refusal("SELECT nope FROM jobs"), "no such column: nope"));
  EXPECT_TRUE(contains(refusal("SELECT abs(-9223372036854775807 - 1)"), "integer overflow"));
  EXPECT_TRUE(contains(refusal(""), "no SQL statement"));
  EXPECT_TRUE(contains(refusal("  ;  -- only a comment\n"), "no SQL statement"));
}

TEST_F(Query, OnlyOneStatement) {
  EXPECT_TRUE(contains(refusal("SELECT 1; SELECT 2"), "only one statement"));
  EXPECT_TRUE(contains(refusal("SELECT 1; DELETE FROM jobs"), "only one statement"));
  EXPECT_TRUE(contains(refusal("SELECT 1; garbage"), "only one statement"));
  // Trailing blanks, semicolons and comments are fine.
  EXPECT_EQ(query_readonly(file_, "SELECT 1;").rows.size(), 1u);
  EXPECT_EQ(query_readonly(file_, "  SELECT 1 ;  ; \n -- done\n").rows.size(), 1u);
  EXPECT_EQ(query_readonly(file_, "; SELECT 1").rows.size(), 1u);
  Catalog cat(file_);
  EXPECT_EQ(cat.jobs().size(), 1u);
}

TEST(QueryFile, ARootWithoutACatalogueIsAClearInputError) {
  TempDir dir("catalog-query");
  try {
    query_readonly(Catalog::default_path(dir.path()), "SELECT 1");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "no catalogue")) << e.what();
    EXPECT_TRUE(contains(e.what(), "catalog.sqlite")) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(Catalog::default_path(dir.path())));  // not created
}

TEST(QueryFile, ReadsWhileAWriterIsOpen) {
  TempDir dir("catalog-query");
  const auto file = Catalog::default_path(dir.path());
  Catalog writer(file);
  writer.submit_job("a", "{}", "sha", 1.0);
  EXPECT_EQ(query_readonly(file, "SELECT count(*) FROM jobs").rows.at(0).at(0), Value{1});
  writer.submit_job("b", "{}", "sha", 1.0);  // the reader is closed; the writer goes on
  EXPECT_EQ(query_readonly(file, "SELECT count(*) FROM jobs").rows.at(0).at(0), Value{2});
}

// ---- formats ------------------------------------------------------------------------------------

QueryResult sample_result() {
  QueryResult r;
  r.columns = {"a", "b,c", "n"};
  r.rows.push_back({std::string("he said \"hi\""), std::string("line\nbreak"), std::int64_t{3}});
  r.rows.push_back({std::monostate{}, std::string(), 0.1});
  r.rows.push_back({std::string("plain"), std::string("x"), 1.0});
  return r;
}

TEST(QueryFormat, CsvQuotesAsRfc4180) {
  EXPECT_EQ(format_csv(sample_result()),
            "a,\"b,c\",n\n"
            "\"he said \"\"hi\"\"\",\"line\nbreak\",3\n"
            ",\"\",0.1\n"  // NULL is empty, an empty string is ""
            "plain,x,1.0\n");
  QueryResult cr{{"x"}, {{std::string("a\rb")}, {std::string("lead ,")}}};
  EXPECT_EQ(format_csv(cr), "x\n\"a\rb\"\n\"lead ,\"\n");
}

TEST(QueryFormat, JsonIsAnArrayOfObjects) {
  EXPECT_EQ(format_json(sample_result()),
            "[\n"
            "  {\"a\": \"he said \\\"hi\\\"\", \"b,c\": \"line\\nbreak\", \"n\": 3},\n"
            "  {\"a\": null, \"b,c\": \"\", \"n\": 0.10000000000000001},\n"
            "  {\"a\": \"plain\", \"b,c\": \"x\", \"n\": 1}\n"
            "]\n");
  QueryResult esc{
      {"x", "x", "y"},
      {{std::string("tab\there\\ \x01"), std::numeric_limits<double>::infinity(), -0.3}}};
  EXPECT_EQ(format_json(esc),
            "[\n  {\"x\": \"tab\\there\\\\ \\u0001\", \"x:2\": null, \"y\": "
            "-0.29999999999999999}\n]\n");
  EXPECT_EQ(format_json(QueryResult{{"x"}, {}}), "[]\n");
}

TEST(QueryFormat, TableIsAligned) {
  EXPECT_EQ(format_table(sample_result()),
            "a             b,c          n\n"
            "------------  -----------  ---\n"
            "he said \"hi\"  line\\nbreak    3\n"
            "NULL                       0.1\n"
            "plain         x            1.0\n"
            "(3 rows)\n");
  EXPECT_EQ(format_table(QueryResult{{"n"}, {{std::int64_t{7}}}}), "n\n-\n7\n(1 row)\n");
  // Width counts UTF-8 code points: "µm" is two wide.
  EXPECT_EQ(format_table(QueryResult{{"unit", "v"}, {{std::string("µm"), std::int64_t{1}}}}),
            "unit  v\n----  -\nµm    1\n(1 row)\n");
}

}  // namespace
}  // namespace spoutdem::catalog
