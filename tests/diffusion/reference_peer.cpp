// Compares geomhair with the k-diffusion formulas re-implemented in torch float64
// (tests/diffusion/kdiffusion_reference.py) on schedules, steps, scalings, densities and samplers.

#include "geomhair_test.hpp"

#include <geomhair/core/json.hpp>
#include <geomhair/diffusion.hpp>

#include <cmath>
#include <limits>

using batch = geomhair::diffusion_batch<double>;

namespace {

batch to_batch(const geomhair::json& rows) {
  batch m(Eigen::Index(rows.size()), Eigen::Index(rows[0].size()));
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < rows[r].size(); ++c) m(Eigen::Index(r), Eigen::Index(c)) = rows[r][c].as_number();
  return m;
}
std::vector<double> to_vector(const geomhair::json& a) {
  std::vector<double> v;
  for (std::size_t i = 0; i < a.size(); ++i) v.push_back(a[i].as_number());
  return v;
}
double number(const geomhair::json& o, const char* key) { return o.at(key).as_number(); }

}  // namespace

TEST_CASE("geomhair matches k-diffusion's formulas evaluated by torch in float64") {
  GEOMHAIR_REQUIRE_PYTHON("torch");
  geomhair_test::temp_dir dir("diffusion-reference");
  const std::string out = dir / "reference.json";
  std::string log;
  REQUIRE(geomhair_test::run("'" + geomhair_test::python() + "' '" + geomhair_test::source_dir() +
                                 "/tests/diffusion/kdiffusion_reference.py' '" + out + "'",
                             &log) == 0);
  const geomhair::json ref = geomhair::json::parse_file(out);

  double worst = 0;
  const auto compare = [&worst](double ours, double theirs, double tolerance) {
    const double scale = std::fmax(1.0, std::fabs(theirs));
    worst = std::fmax(worst, std::fabs(ours - theirs) / scale);
    CHECK(std::fabs(ours - theirs) <= tolerance * scale);
  };

  for (const geomhair::json& k : ref.at("karras").as_array()) {
    const std::vector<double> s =
        geomhair::karras_sigmas(int(number(k, "n")), number(k, "sigma_min"), number(k, "sigma_max"), number(k, "rho"));
    const std::vector<double> r = to_vector(k.at("sigmas"));
    REQUIRE(s.size() == r.size());
    for (std::size_t i = 0; i < s.size(); ++i) compare(s[i], r[i], 1e-13);
  }
  for (const geomhair::json& a : ref.at("ancestral").as_array()) {
    const geomhair::ancestral_step s =
        geomhair::get_ancestral_step(number(a, "from"), number(a, "to"), number(a, "eta"));
    compare(s.sigma_down, number(a, "down"), 1e-13);
    compare(s.sigma_up, number(a, "up"), 1e-13);
  }
  for (const geomhair::json& c : ref.at("scalings").as_array()) {
    const double sigma = number(c, "sigma"), sd = number(c, "sigma_data");
    const geomhair::edm_scalings s = geomhair::edm_preconditioning(sigma, sd);
    compare(s.c_skip, number(c, "c_skip"), 1e-14);
    compare(s.c_out, number(c, "c_out"), 1e-14);
    compare(s.c_in, number(c, "c_in"), 1e-14);
    compare(s.c_noise, number(c, "c_noise"), 1e-14);
    compare(geomhair::edm_output_loss_weight(geomhair::loss_weighting::karras, sigma, sd), number(c, "weight_f_karras"),
            1e-14);
    compare(geomhair::edm_output_loss_weight(geomhair::loss_weighting::soft_min_snr, sigma, sd),
            number(c, "weight_f_soft-min-snr"), 1e-14);
    compare(geomhair::edm_output_loss_weight(geomhair::loss_weighting::snr, sigma, sd), number(c, "weight_f_snr"),
            1e-14);
  }
  for (const geomhair::json& d : ref.at("densities").as_array()) {
    const std::string name = d.at("name").as_string();
    const geomhair::json& p = d.at("params");
    geomhair::sigma_density density;
    if (name == "lognormal") density = geomhair::log_normal_density(number(p, "p_mean"), number(p, "p_std"));
    if (name == "loguniform") density = geomhair::log_uniform_density(number(p, "min"), number(p, "max"));
    if (name == "loglogistic") {
      const double max = p.at("max").is_null() ? std::numeric_limits<double>::infinity() : number(p, "max");
      density = geomhair::log_logistic_density(number(p, "loc"), number(p, "scale"), number(p, "min"), max);
    }
    if (name == "v-diffusion")
      density = geomhair::v_diffusion_density(number(p, "sigma_data"), number(p, "min"), number(p, "max"));
    if (name == "cosine-interpolated")
      density = geomhair::cosine_interpolated_density(number(p, "image_d"), number(p, "noise_d_low"),
                                                      number(p, "noise_d_high"), number(p, "sigma_data"),
                                                      number(p, "min"), number(p, "max"));
    const std::vector<double> u = to_vector(d.at("u")), sigma = to_vector(d.at("sigma"));
    for (std::size_t i = 0; i < u.size(); ++i) {
      INFO(name << " at u = " << u[i]);
      const double ours = geomhair::sigma_from_uniform(density, u[i]);
      CHECK(std::fabs(ours - sigma[i]) <= 1e-12 * std::fmax(std::fabs(sigma[i]), 1e-300));
      worst = std::fmax(worst, std::fabs(ours - sigma[i]) / std::fmax(std::fabs(sigma[i]), 1e-300));
    }
  }

  const geomhair::json& sc = ref.at("sampler_case");
  const geomhair::json& gm = sc.at("mixture");
  geomhair::gaussian_mixture g;
  g.means = to_batch(gm.at("means"));
  const std::vector<double> stds = to_vector(gm.at("stds")), weights = to_vector(gm.at("weights"));
  g.stddevs = Eigen::Map<const Eigen::VectorXd>(stds.data(), Eigen::Index(stds.size()));
  g.weights = Eigen::Map<const Eigen::VectorXd>(weights.data(), Eigen::Index(weights.size()));
  const auto model = geomhair::gaussian_mixture_denoiser<double>(g);
  const geomhair::json& md = ref.at("mixture_denoise");
  const std::vector<double> md_sigma = to_vector(md.at("sigma"));
  const batch md_out = geomhair::gaussian_mixture_denoise<double>(
      g, to_batch(md.at("x")), Eigen::Map<const Eigen::VectorXd>(md_sigma.data(), Eigen::Index(md_sigma.size())));
  const batch md_ref = to_batch(md.at("denoised"));
  for (Eigen::Index i = 0; i < md_out.size(); ++i) compare(md_out.data()[i], md_ref.data()[i], 1e-13);

  const std::vector<double> noise = to_vector(sc.at("noise"));
  const std::vector<double> sigmas = to_vector(sc.at("sigmas"));
  const std::vector<double> ours = geomhair::karras_sigmas(12, 0.01, 20.0);
  REQUIRE(ours.size() == sigmas.size());
  for (std::size_t i = 0; i < ours.size(); ++i) compare(ours[i], sigmas[i], 1e-13);
  for (const geomhair::json& run : sc.at("runs").as_array()) {
    const std::string name = run.at("sampler").as_string();
    const geomhair::json& p = run.at("params");
    geomhair::sampler_params params;
    if (const geomhair::json* v = p.find("s_churn")) params.s_churn = v->as_number();
    if (const geomhair::json* v = p.find("s_tmin")) params.s_tmin = v->as_number();
    if (const geomhair::json* v = p.find("s_tmax")) params.s_tmax = v->as_number();
    if (const geomhair::json* v = p.find("s_noise")) params.s_noise = v->as_number();
    if (const geomhair::json* v = p.find("eta")) params.eta = v->as_number();
    std::size_t position = 0;
    const geomhair::noise_source replay = geomhair::noise_source::from_function([&]() { return noise.at(position++); });
    batch x = to_batch(sc.at("x0"));
    geomhair::sample(geomhair::parse_sampler_kind(name), model, x, sigmas, replay, batch(), params);
    INFO(name);
    CHECK(position == std::size_t(number(run, "noise_used")));
    const batch expected = to_batch(run.at("x"));
    for (Eigen::Index i = 0; i < x.size(); ++i) compare(x.data()[i], expected.data()[i], 1e-11);
  }
  MESSAGE("largest relative difference from the torch float64 reference: " << worst);
}
