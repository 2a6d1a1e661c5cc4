#include <geomhair/core/json.hpp>

#include <cmath>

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

TEST_CASE("json_writer streams exactly what json::dump writes, at every indent") {
  geomhair::json tree = geomhair::json::object();
  tree["width"] = 640;
  tree["ratio"] = 0.1;
  tree["big"] = 1e300;
  tree["nan"] = std::nan("");
  tree["name"] = "quote \" and \\ and \n";
  tree["empty_list"] = geomhair::json::array();
  tree["empty_object"] = geomhair::json::object();
  geomhair::json pixels = geomhair::json::array();
  pixels.push_back(geomhair::json::array({geomhair::json(3), geomhair::json(4)}));
  pixels.push_back(geomhair::json::array({geomhair::json(5.5), geomhair::json(-6)}));
  tree["pixels"] = pixels;
  geomhair::json inner = geomhair::json::object();
  inner["flag"] = true;
  inner["list"] = geomhair::json::array({geomhair::json(1), geomhair::json(2)});
  geomhair::json nested = geomhair::json::array();
  nested.push_back(inner);
  tree["nested"] = nested;
  for (int indent : {-1, 0, 2, 4}) {
    std::string text;
    {
      geomhair::json_writer w(text, indent);
      w.begin_object();
      w.key("width");
      w.value(640);
      w.key("ratio");
      w.value(0.1);
      w.key("big");
      w.value(1e300);
      w.key("nan");
      w.value(std::nan(""));
      w.key("name");
      w.value("quote \" and \\ and \n");
      w.key("empty_list");
      w.begin_array();
      w.end_array();
      w.key("empty_object");
      w.begin_object();
      w.end_object();
      w.key("pixels");
      w.begin_array();
      w.flat_array({3.0, 4.0});
      w.flat_array({5.5, -6.0});
      w.end_array();
      w.key("nested");
      w.value(nested);  // a tree inside the stream, re-indented to its depth
      w.end_object();
    }
    CHECK_MESSAGE(text == tree.dump(indent), "indent " << indent);
  }
}
