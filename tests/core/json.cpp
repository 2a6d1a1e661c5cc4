#include <geomhair/core/json.hpp>

#include "geomhair_test.hpp"

TEST_CASE("json: build, dump, parse round trip") {
  geomhair::json j;
  j["vertices"] = 3943;
  j["seconds"] = 0.25;
  j["name"] = "Bangs \"head\"\n";
  j["closed"] = true;
  j["lines"].push_back(geomhair::json::object({{"type", "ridge"}, {"strength", 1.5}}));
  j["curve"] = geomhair::json::array({1.0, 2.5, 3.0});
  const std::string text = j.dump();
  CHECK(text.find("\"vertices\": 3943") != std::string::npos);
  CHECK(text.find("[1, 2.5, 3]") != std::string::npos);
  const geomhair::json back = geomhair::json::parse(text);
  CHECK(back.at("vertices").as_number() == 3943);
  CHECK(back.at("name").as_string() == "Bangs \"head\"\n");
  CHECK(back.at("lines")[0].at("type").as_string() == "ridge");
  CHECK(back.dump() == text);
  CHECK(back.as_object().front().first == "vertices");  // insertion order kept
}

TEST_CASE("json: parse errors name the line") {
  try {
    geomhair::json::parse("{\n\"a\": 1,\n\"b\": }", "s.json");
    FAIL("expected an error");
  } catch (const geomhair::error& e) {
    CHECK(std::string(e.what()).rfind("s.json:3:", 0) == 0);
  }
  CHECK_THROWS_AS(geomhair::json::parse("[1, 2"), geomhair::error);
  CHECK_THROWS_AS(geomhair::json::parse("1 2"), geomhair::error);
  CHECK_THROWS_AS(geomhair::json::parse(std::string(10000, '[')), geomhair::error);
  CHECK(geomhair::json::parse("\"\\u00e9\"").as_string() == "\xc3\xa9");
  CHECK(geomhair::json(std::nan("")).dump(-1) == "null");
}
