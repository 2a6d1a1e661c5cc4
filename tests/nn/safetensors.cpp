// safetensors: round trips in F32/F16/BF16, half conversions, loading by name, and a reader
// that rejects malformed files with clear errors.
#include "nn_test_util.hpp"

#include <cstring>

using namespace nn_test;

namespace {
std::string header_file(const std::string& json_text, std::size_t data_bytes, std::uint64_t declared = 0) {
  std::string out;
  const std::uint64_t n = declared ? declared : json_text.size();
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<char>((n >> (8 * b)) & 0xff));
  out += json_text;
  out += std::string(data_bytes, '\0');
  return out;
}
std::string error_of(const std::string& bytes) {
  try {
    nn::parse_safetensors(bytes, "bad.safetensors");
  } catch (const geomhair::error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("half and bfloat16 conversions round to nearest even") {
  CHECK(nn::half_to_float(0x3c00) == 1.0f);
  CHECK(nn::half_to_float(0xc000) == -2.0f);
  CHECK(nn::half_to_float(0x0001) == std::ldexp(1.0f, -24));
  CHECK(nn::half_to_float(0x7bff) == 65504.0f);
  CHECK(std::isinf(nn::half_to_float(0x7c00)));
  CHECK(std::isnan(nn::half_to_float(0x7e00)));
  // Every half value survives a round trip through float.
  for (std::uint32_t h = 0; h < 65536; ++h) {
    const std::uint16_t u = static_cast<std::uint16_t>(h);
    const float f = nn::half_to_float(u);
    if (std::isnan(f)) continue;
    REQUIRE(nn::float_to_half(f) == u);
  }
  CHECK(nn::float_to_half(1.0f + std::ldexp(1.0f, -11)) == 0x3c00);  // tie → even
  CHECK(nn::float_to_half(65520.0f) == 0x7c00);
  CHECK(nn::bf16_to_float(nn::float_to_bf16(3.140625f)) == 3.140625f);
  CHECK(nn::float_to_bf16(1.0f + std::ldexp(1.0f, -8)) == 0x3f80);  // tie → even
}

TEST_CASE("safetensors round trip in every dtype and load into a store by name") {
  geomhair_test::temp_dir dir("nn_safetensors");
  nn::parameter_store store;
  geomhair::rng g(1);
  nn::mlp net(store, "net", {{3, 5, 2}, nn::activation::relu, nn::activation::none, true}, g);
  CHECK(store.find("net.0.weight"));
  CHECK(store.find("net.2.bias"));
  for (auto dt : {nn::storage_dtype::f32, nn::storage_dtype::f16, nn::storage_dtype::bf16}) {
    const std::string path = dir / (std::string("m_") + nn::dtype_name(dt) + ".safetensors");
    nn::save_safetensors(store, path, {{"format", "pt"}}, dt);
    auto content = nn::read_safetensors(path);
    REQUIRE(content.tensors.size() == 4);
    CHECK(content.metadata.at(0).second == "pt");
    for (const auto& [name, t] : content.tensors) {
      const nn::tensor& orig = store.get(name).value;
      REQUIRE(t.shape() == orig.shape());
      const double tol = dt == nn::storage_dtype::f32 ? 0.0 : (dt == nn::storage_dtype::f16 ? 1e-3 : 8e-3);
      CHECK(rel_error(to_double(t), to_double(orig)) <= tol);
    }
  }
  nn::parameter_store other;
  geomhair::rng g2(2);
  nn::mlp net2(other, "net", {{3, 5, 2}, nn::activation::relu, nn::activation::none, true}, g2);
  nn::load_safetensors(other, dir / "m_F32.safetensors");
  CHECK(std::memcmp(other.get("net.0.weight").value.data(), store.get("net.0.weight").value.data(), 15 * 4) == 0);

  // A model with a different shape gets an error naming the tensor and both shapes.
  nn::parameter_store wrong;
  nn::mlp net3(wrong, "net", {{3, 6, 2}, nn::activation::relu, nn::activation::none, true}, g2);
  try {
    nn::load_safetensors(wrong, dir / "m_F32.safetensors");
    FAIL("no error");
  } catch (const geomhair::error& e) {
    const std::string what = e.what();
    CHECK(what.find("net.0.weight") != std::string::npos);
    CHECK(what.find("[5, 3]") != std::string::npos);
    CHECK(what.find("[6, 3]") != std::string::npos);
  }
  nn::parameter_store more;
  nn::mlp net4(more, "net", {{3, 5, 2}, nn::activation::relu, nn::activation::none, true}, g2);
  more.add("extra.weight", {2});
  try {
    nn::load_safetensors(more, dir / "m_F32.safetensors");
    FAIL("no error");
  } catch (const geomhair::error& e) {
    CHECK(std::string(e.what()).find("missing tensor 'extra.weight'") != std::string::npos);
  }
}

TEST_CASE("the safetensors reader rejects malformed files") {
  CHECK(error_of("abc").find("truncated") != std::string::npos);
  CHECK(error_of(header_file("{}", 0, 1000)).find("beyond the end") != std::string::npos);
  CHECK(!error_of(header_file("{\"a\": ", 0)).empty());
  CHECK(error_of(header_file("[1]", 0)).find("not a JSON object") != std::string::npos);
  CHECK(error_of(header_file(R"({"w":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})", 4)).find("outside") !=
        std::string::npos);
  CHECK(error_of(header_file(R"({"w":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", 8)).find("needs 12") !=
        std::string::npos);
  CHECK(error_of(header_file(R"({"w":{"dtype":"I8","shape":[3],"data_offsets":[0,3]}})", 3)).find("not supported") !=
        std::string::npos);
  CHECK(error_of(header_file(R"({"w":{"dtype":"F32","shape":[-1],"data_offsets":[0,0]}})", 0)).find("non-negative") !=
        std::string::npos);
  CHECK(error_of(header_file(R"({"w":{"dtype":"F32","shape":[1e30,1e30],"data_offsets":[0,0]}})", 0)) != "");
  CHECK(error_of(header_file(R"({"w":{"dtype":"F32","shape":[1],"data_offsets":[4,0]}})", 4)).find("outside") !=
        std::string::npos);
  CHECK(error_of(header_file(R"({"w":{"dtype":"F32","shape":[1]}})", 4)).find("data_offsets") != std::string::npos);
  CHECK(
      error_of(
          header_file(
              R"({"w":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"w":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})",
              4))
          .find("twice") != std::string::npos);
  // A valid file for contrast.
  CHECK(error_of(header_file(R"({"w":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", 4)).empty());
}
