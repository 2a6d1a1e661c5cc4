#pragma once
/// \file hair_prompt.hpp
/// Text → the hair prior's attribute vector (prior_data.hpp) by a keyword parser: no language
/// model, a documented vocabulary, and the words it did not know reported back.
///
/// Vocabulary (case-insensitive; punctuation and hyphens separate words):
///   length     short | medium, mid-length, shoulder | long
///   texture    straight | wavy, waves, wave | curly, curls, curl
///   styles     bangs, fringe | ponytail, pony | bun
///   parting    side, side-parted | centre, center, middle | back, slicked, combed (no parting)
///   volume     voluminous, thick, big, full (×1.4 the style's) | flat, thin, sleek (×0.7)
///   ignored    hair, hairstyle, with, and, a, an, the, of, in, parting, parted, part, style, her, his
/// Unset entries take the procedural styles' defaults: medium length, a side parting (none for
/// a ponytail or bun), the style's volume. One procedural style per prompt: of several texture
/// or style words (curly, bangs, bun, ...) the last wins.

#include <algorithm>
#include <cctype>
#include <set>
#include <string>
#include <vector>

#include "prior_data.hpp"

namespace geomhair {

struct hair_prompt_result {
  std::vector<float> attributes;     ///< hair_attribute_count values
  std::vector<std::string> unknown;  ///< words not in the vocabulary, in order
  hairstyle_options options;         ///< the procedural style the attributes describe
};

inline hair_prompt_result parse_hair_prompt(const std::string& text) {
  std::vector<std::string> words;
  std::string w;
  for (char ch : text + " ") {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (std::isalnum(c)) w += char(std::tolower(c));
    else if (!w.empty()) words.push_back(w), w.clear();
  }
  static const std::set<std::string> ignored = {"hair", "hairstyle", "with",   "and",  "a",     "an",  "the", "of",
                                                "in",   "parting",   "parted", "part", "style", "her", "his"};
  hairstyle_options o;
  bool parting_set = false;
  double volume_factor = 1.0;
  hair_prompt_result r;
  for (const std::string& x : words) {
    if (x == "short") o.length = hair_length::short_hair;
    else if (x == "medium" || x == "mid" || x == "length" || x == "shoulder") o.length = hair_length::medium;
    else if (x == "long") o.length = hair_length::long_hair;
    else if (x == "straight") o.style = hairstyle::straight;
    else if (x == "wavy" || x == "waves" || x == "wave") o.style = hairstyle::wavy;
    else if (x == "curly" || x == "curls" || x == "curl") o.style = hairstyle::curly;
    else if (x == "bangs" || x == "fringe") o.style = hairstyle::bangs;
    else if (x == "ponytail" || x == "pony") o.style = hairstyle::ponytail;
    else if (x == "bun") o.style = hairstyle::bun;
    else if (x == "side") o.parting = hair_parting::side, parting_set = true;
    else if (x == "centre" || x == "center" || x == "middle") o.parting = hair_parting::center, parting_set = true;
    else if (x == "back" || x == "slicked" || x == "combed") o.parting = hair_parting::none, parting_set = true;
    else if (x == "voluminous" || x == "thick" || x == "big" || x == "full") volume_factor = 1.4;
    else if (x == "flat" || x == "thin" || x == "sleek") volume_factor = 0.7;
    else if (!ignored.count(x)) r.unknown.push_back(x);
  }
  if (!parting_set) o.parting = hair_parting::automatic;
  hairstyle_options d = o;
  d.volume = 0;
  o.volume = detail::style_volume(d) * volume_factor;
  r.options = o;
  r.attributes = hairstyle_attributes(o);
  return r;
}

}  // namespace geomhair
