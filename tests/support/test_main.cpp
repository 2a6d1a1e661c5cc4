// The test main of every area's executable. Besides doctest's own main it fails a run whose
// filters matched no test case: CTest runs one test case per entry through `--test-case=NAME`,
// and a name that CTest cannot pass through intact (a ';' splits it) would otherwise run nothing
// and still report success.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdio>

namespace {

struct run_counts {
  bool finished = false;
  unsigned passing_filters = 0;
};

run_counts& counts() {
  static run_counts c;
  return c;
}

struct count_listener : doctest::IReporter {
  explicit count_listener(const doctest::ContextOptions&) {}
  void report_query(const doctest::QueryData&) override {}
  void test_run_start() override {}
  void test_run_end(const doctest::TestRunStats& stats) override {
    counts().finished = true;
    counts().passing_filters = stats.numTestCasesPassingFilters;
  }
  void test_case_start(const doctest::TestCaseData&) override {}
  void test_case_reenter(const doctest::TestCaseData&) override {}
  void test_case_end(const doctest::CurrentTestCaseStats&) override {}
  void test_case_exception(const doctest::TestCaseException&) override {}
  void subcase_start(const doctest::SubcaseSignature&) override {}
  void subcase_end() override {}
  void log_assert(const doctest::AssertData&) override {}
  void log_message(const doctest::MessageData&) override {}
  void test_case_skipped(const doctest::TestCaseData&) override {}
};

REGISTER_LISTENER("geomhair_run_counts", 1, count_listener);

}  // namespace

int main(int argc, char** argv) {
  doctest::Context context(argc, argv);
  const int result = context.run();
  if (context.shouldExit()) return result;
  if (result == 0 && counts().finished && counts().passing_filters == 0) {
    std::fprintf(stderr, "geomhair tests: no test case matched the filters given on the command line\n");
    return 3;
  }
  return result;
}
