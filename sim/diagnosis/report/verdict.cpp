// The honest verdict: explained or not, the shape of what is left, the words.
#include <cmath>
#include <set>
#include <sstream>

#include "sim/diagnosis/fmt.h"
#include "sim/diagnosis/model/library.h"
#include "sim/diagnosis/policy.h"
#include "sim/diagnosis/report/classify.h"
#include "sim/diagnosis/report/report.h"
#include "sim/io/format.h"

namespace quadsun::diagnosis {
namespace {

// Least-squares slope of the residual against the model level, per channel, over the used entries
// above 5 % of the largest level: (slope as a fraction of the level, its z).
std::pair<double, double> LevelSlope(const Data& d, const std::vector<Channels>& model, int i) {
  double top = 0;
  for (size_t k = 0; k < d.y.size(); ++k) top = std::max(top, model[k][i]);
  double sx = 0, sy = 0, sxx = 0, sxy = 0, n = 0;
  for (size_t k = 0; k < d.y.size(); ++k) {
    if (!d.use[4 * k + i] || model[k][i] < kLitFraction * top) continue;
    const double x = model[k][i], r = d.y[k][i] - model[k][i];
    sx += x, sy += r, sxx += x * x, sxy += x * r, ++n;
  }
  const double var = sxx - sx * sx / std::max(n, 1.0);
  if (n < 10 || !(var > 0)) return {0, 0};
  const double b = (sxy - sx * sy / n) / var;
  return {b, b / (d.sigma / std::sqrt(var))};
}

// What the unexplained residual looks like, in words, from the regions left and the level slopes.
std::string Pattern(const Data& d, const std::vector<Channels>& model,
                    const std::vector<Region>& left) {
  int up = 0, down = 0;
  double mean_slope = 0;
  for (int i = 0; i < 4; ++i) {
    const auto [b, z] = LevelSlope(d, model, i);
    if (z > 5) ++up;
    if (z < -5) ++down;
    mean_slope += b / 4;
  }
  // Channels with a level band or a chi^2 excess left.
  std::set<char> level_channels, channel_channels;
  bool time = false, attitude = false, temperature = false;
  for (const Region& r : left) {
    temperature = temperature || r.kind == RegionKind::kTemperature;
    if (r.kind == RegionKind::kLevel) level_channels.insert(r.channel);
    if (r.kind == RegionKind::kChannel) channel_channels.insert(r.channel);
    time = time || r.kind == RegionKind::kTime;
    attitude = attitude || r.kind == RegionKind::kAttitude;
  }
  std::vector<std::string> says;
  if (level_channels.size() >= 3 || up >= 3 || down >= 3) {
    std::string how = "depends on the signal level";
    if (up >= 3 || down >= 3)
      how = std::string(up >= 3 ? "grows" : "falls") + " with the signal level (" +
            FormatPercent(mean_slope) + " of the level on average)";
    says.push_back("the residual " + how +
                   " in every channel: a gain or converter nonlinearity, or another "
                   "level-dependent effect the library lacks?");
  }
  if (channel_channels.size() == 1 || channel_channels.size() == 2) {
    std::string which;
    for (char c : channel_channels) which += (which.empty() ? "" : " and ") + std::string(1, c);
    says.push_back("channel" + std::string(channel_channels.size() > 1 ? "s " : " ") + which +
                   " disagree" + (channel_channels.size() > 1 ? "" : "s") +
                   " more than the others: gain, offset, polarity or wiring (a swapped or "
                   "inverted channel)?");
  }
  if (temperature && says.empty())
    says.push_back(
        "the residual changes with the temperature: a temperature dependence the library lacks "
        "(of the gap, the height, the noise, or a law other than the dark current's doubling and "
        "a linear gain)?");
  if (time && says.empty())
    says.push_back(
        "the residual changes with time: a drift (temperature?) or a time-varying "
        "background?");
  if (attitude && says.empty())
    says.push_back(
        "the mismatch varies over the field: optics the library lacks (aperture "
        "shape, vignetting, a reflection) or a wiring fault that moves the spot?");
  if (says.empty()) says.push_back("no simple pattern in level, channel, time or attitude");
  std::string out;
  for (size_t i = 0; i < says.size(); ++i) out += (i ? "; " : "") + says[i];
  return out;
}

// The chi^2/dof the noise alone stays under (DiagnosisPolicy::noise_sigmas, model_margin).
double NoiseLimit(const Diagnosis& out) {
  return 1 + kPolicy.noise_sigmas * std::sqrt(2 / std::max(out.final.dof, 1.0)) +
         kPolicy.model_margin;
}

// A detector family in words: "a pin-cushion PSD", "a quadrant photodiode", ...
std::string FamilyWords(DetectorFamily f) {
  switch (f) {
    case DetectorFamily::kQuadrant:
      return "a quadrant photodiode";
    case DetectorFamily::kPsdPinCushion:
      return "a pin-cushion PSD";
    default:
      return "a duo- or tetra-lateral PSD";
  }
}

// The verdict's first sentence when the detector family was found (everything else was fitted
// under it): the family from the fitted model, L from the effect's parameters; else empty.
std::string FamilySentence(const Diagnosis& out, const SensorConfig& nominal) {
  for (const AddedEffect& e : out.effects) {
    if (e.name != "detector_family" && e.name != "detector_family_of_psd") continue;
    const DetectorFamily f = out.fitted.sensor.detector.family;
    std::string s = "The recording follows " + FamilyWords(f);
    for (const FittedParameter& p : e.params)
      if (p.key == "sensor.psd.resistance_length_mm") s += " (L = " + Fmt(p.value, 4) + " mm)";
    return s + ", not " + FamilyWords(nominal.detector.family) + ". ";
  }
  return "";
}

}  // namespace

bool FitsToNoise(const Diagnosis& out) {
  return out.final.chi2_dof <= NoiseLimit(out) && out.regions_after.empty();
}

void Judge(const Data& d, const std::vector<Channels>& model, const DiagnosisOptions& opt,
           const SensorConfig& nominal, const Classification& c, Diagnosis& out) {
  const double limit = NoiseLimit(out);
  out.explained = c.tier == Tier::kExplained;
  out.classification = TierName(c.tier);
  out.signatures_replace_partial = c.nominal_signatures;
  std::ostringstream v;
  if (out.explained && out.effects.empty()) {
    v << "The nominal model fits the recording to the noise (chi2/dof " << Fmt(out.final.chi2_dof)
      << " with sigma " << Fmt(1e3 * out.noise_sigma_V)
      << " mV); no candidate effect improves the BIC by "
      << "more than " << Fmt(opt.significance_bic) << ": nothing is reported.";
  } else if (out.explained) {
    v << "The nominal model misses ";
    for (size_t i = 0; i < out.effects.size(); ++i) {
      v << (i ? (i + 1 == out.effects.size() ? " and " : ", ") : "") << out.effects[i].name;
      if (!out.effects[i].setting.empty()) v << " (" << out.effects[i].setting << ")";
    }
    v << ". With them the residual falls from " << Fmt(1e3 * out.baseline.rms_V) << " mV (chi2/dof "
      << Fmt(out.baseline.chi2_dof) << ") to " << Fmt(1e3 * out.final.rms_V) << " mV (chi2/dof "
      << Fmt(out.final.chi2_dof) << ").";
    for (const AddedEffect& e : out.effects)
      if (!e.ambiguous_with.empty()) {
        v << " The data cannot tell " << e.name << " from ";
        for (size_t i = 0; i < e.ambiguous_with.size(); ++i)
          v << (i ? (i + 1 == e.ambiguous_with.size() ? " or " : ", ") : "") << e.ambiguous_with[i];
        v << " (ambiguous).";
      }
    int listed = 0;
    for (const RejectedCandidate& r : out.rejected) {
      if (!r.preferred || listed == 3) continue;
      v << (listed++ ? ";" : " Preferred by the data but not named:") << " " << r.name << " "
        << r.reason;
    }
    if (listed) v << ".";
  } else {
    // The classification's split: found (decisive) and partial.
    std::vector<AddedEffect> named = std::move(out.effects);
    out.effects.clear();
    for (size_t i = 0; i < named.size(); ++i)
      (c.found[i] ? out.effects : out.partial).push_back(std::move(named[i]));
    out.pattern.clear();
    for (const SignatureFound& f : out.signatures)
      out.pattern += (out.pattern.empty() ? "" : "; and, in what it leaves, ") + f.text;
    if (out.pattern.empty()) out.pattern = Pattern(d, model, out.regions_after);
    if (!out.effects.empty()) {
      v << "The nominal model misses ";
      for (size_t i = 0; i < out.effects.size(); ++i) {
        const AddedEffect& e = out.effects[i];
        v << (i ? (i + 1 == out.effects.size() ? " and " : ", ") : "") << e.name;
        if (!e.setting.empty()) v << " (" << e.setting << ")";
      }
      double removed = 0;
      for (const AddedEffect& e : out.effects)
        if (!e.with_previous) removed += e.mismatch_removed;  // a combination once
      v << ": found, removing " << Fmt(100 * removed, 3) << " % of the mismatch.";
      for (const AddedEffect& e : out.effects)
        if (e.described_gain > 0)
          v << " " << e.name << " removes " << Fmt(100 * e.mismatch_removed, 2)
            << " % of it and is found beside the description of what is left (the described score "
               "falls by "
            << Fmt(e.described_gain, 3) << " with it).";
      v << " The remainder is not explained by the library: ";
    } else {
      v << "Nothing in the library explains the recording: ";
    }
    v << "the best model leaves " << Fmt(1e3 * out.final.rms_V) << " mV (chi2/dof "
      << Fmt(out.final.chi2_dof) << ", the noise alone would give at most " << Fmt(limit)
      << "; the nominal model " << Fmt(1e3 * out.baseline.rms_V) << " mV, chi2/dof "
      << Fmt(out.baseline.chi2_dof) << ")";
    if (!out.regions_after.empty())
      v << " and " << out.regions_after.size() << " region"
        << (out.regions_after.size() > 1 ? "s" : "")
        << " above the noise (first: " << out.regions_after.front().text << ")";
    v << ". What the data look like: " << out.pattern << ".";
    if (!out.partial.empty() && out.signatures_replace_partial) {
      v << " The library's partial fits (";
      for (size_t i = 0; i < out.partial.size(); ++i) v << (i ? ", " : "") << out.partial[i].name;
      v << ") are not needed: the signature of what the nominal model leaves models it better on "
           "held-out samples.";
    } else if (!out.partial.empty()) {
      v << " Partial explanations (not found effects):";
      for (size_t i = 0; i < out.partial.size(); ++i)
        v << (i ? "," : "") << " " << out.partial[i].name << " removes "
          << Fmt(100 * out.partial[i].mismatch_removed, 2) << " % of the mismatch";
      v << ".";
    }
    if (out.truthless) {  // what a free direction hides
      v << " Not tried without sun vectors (a free direction absorbs them, up to the cosine "
           "factor):";
      int n = 0;
      for (const Candidate& e : Candidates())
        if (!TriedTruthless(e, nominal, opt.fit_intensity)) v << (n++ ? ", " : " ") << e.name;
      v << ".";
    }
    if (!out.rejected.empty()) {
      v << " Best library fits, rejected:";
      for (size_t i = 0; i < out.rejected.size() && i < 3; ++i)
        v << (i ? ";" : "") << " " << out.rejected[i].name << " " << out.rejected[i].reason;
      v << ".";
    }
  }
  if (out.untested > 0)
    v << " (" << out.untested
      << " lit samples were not tested: too dim to fix their own direction, and not placeable on "
         "a direction path in time; what they hold, e.g. saturated elements, is not seen.)";
  if (out.at_field_edge > 0)
    v << " (" << out.at_field_edge
      << " samples' directions were held at the edge of the field where three elements can be lit"
         " (|tan alpha| <= "
      << Fmt(out.field_edge_tan, 3) << "): the model does not place them inside it.)";
  out.verdict = FamilySentence(out, nominal) + v.str();
}

}  // namespace quadsun::diagnosis
