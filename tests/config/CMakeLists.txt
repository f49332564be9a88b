# Tests of the config module: the repository's jobs, the broken-manifest corpus, overrides, and
# the agreement of the C++ reader with schemas/job.schema.json. nlohmann is used by the tests
# only to edit manifests and to read the schema; it stays private to the config library.
spoutdem_test(test_config
  SOURCES test_jobs.cpp test_parser.cpp test_corpus.cpp test_overrides.cpp test_schema_sync.cpp
          test_bad_input.cpp
  DEPS spoutdem::config nlohmann_json::nlohmann_json
  LABELS config)
