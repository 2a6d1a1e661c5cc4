#include <geomhair/core/progress.hpp>
#include <geomhair/core/progress_bar.hpp>

#include <cstdio>
#include <stdexcept>
#include <vector>

#include "geomhair_test.hpp"

TEST_CASE("progress_throttle reports about `steps` times and always the end") {
  std::vector<std::uint64_t> seen;
  geomhair::progress_callback callback = [&](const geomhair::progress_event& e) {
    CHECK(e.stage == "work");
    CHECK(e.total == 1000);
    seen.push_back(e.done);
  };
  geomhair::progress_throttle tick(callback, "work", 1000, 10);
  for (std::uint64_t i = 1; i <= 1000; ++i) tick(i);
  CHECK(seen.size() >= 10);
  CHECK(seen.size() <= 12);
  CHECK(seen.back() == 1000);
}

TEST_CASE("report_progress forwards every field, an empty callback does nothing, a throw cancels") {
  geomhair::progress_callback none;
  CHECK_NOTHROW(geomhair::report_progress(none, "x", 1, 2));
  geomhair::progress_throttle quiet(none, "x", 10);
  CHECK_NOTHROW(quiet(10));

  int calls = 0;
  geomhair::progress_callback one = [&](const geomhair::progress_event& e) {
    ++calls;
    CHECK(e.stage == "stage");
    CHECK(e.done == 3);
    CHECK(e.total == 7);
    CHECK(e.detail == "loss 0.5");
  };
  geomhair::report_progress(one, "stage", 3, 7, "loss 0.5");
  CHECK(calls == 1);

  // A callback that throws cancels the loop that reports to it: the exception leaves the loop.
  geomhair::progress_callback cancel = [](const geomhair::progress_event& e) {
    if (e.done >= 5) throw std::runtime_error("cancelled");
  };
  geomhair::progress_throttle tick(cancel, "work", 100, 100);
  std::uint64_t reached = 0;
  CHECK_THROWS_WITH_AS(
      [&] {
        for (std::uint64_t i = 1; i <= 100; ++i) {
          reached = i;
          tick(i);
        }
      }(),
      "cancelled", std::runtime_error);
  CHECK(reached == 5);
}

TEST_CASE("progress_bar: plain lines off a terminal, a bar with ETA on one") {
  geomhair_test::temp_dir dir("progress_bar");
  const std::string plain_path = dir / "plain.txt", tty_path = dir / "tty.txt";
  {
    std::FILE* f = std::fopen(plain_path.c_str(), "w");
    REQUIRE(f);
    {
      geomhair::progress_bar bar(f, false, false);
      auto cb = bar.callback();
      for (int i = 1; i <= 50; ++i) cb({"fitting", std::uint64_t(i), 50, "loss 1"});
    }
    std::fclose(f);
  }
  const std::string plain = geomhair_test::read_text(plain_path);
  CHECK(plain.find("fitting: 100% 50/50") != std::string::npos);
  CHECK(plain.find('\r') == std::string::npos);
  {
    std::FILE* f = std::fopen(tty_path.c_str(), "w");
    REQUIRE(f);
    {
      geomhair::progress_bar bar(f, false, true);
      auto cb = bar.callback();
      cb({"optimising", 10, 100, "loss 0.5"});
      cb({"optimising", 100, 100, "loss 0.1"});
    }
    std::fclose(f);
  }
  const std::string tty = geomhair_test::read_text(tty_path);
  CHECK(tty.find("ETA") != std::string::npos);
  CHECK(tty.find("[##") != std::string::npos);
  CHECK(tty.find("loss 0.1") != std::string::npos);
  CHECK(geomhair::progress_bar::format_seconds(3725) == "1h02m");
  CHECK(geomhair::progress_bar::format_seconds(185) == "3m05s");
}
