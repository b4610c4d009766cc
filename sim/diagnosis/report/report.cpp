// The diagnosis report: report.json, report.md, fitted.toml and the residual maps.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "sim/diagnosis/diagnosis.h"
#include "sim/io/errors.h"
#include "sim/io/files.h"
#include "sim/io/format.h"

namespace quadsun {
namespace {

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json Quality(const FitQuality& q) {
  return {{"rms_V", Num(q.rms_V)},
          {"rms", Num(q.rms_V)},
          {"chi2_dof", Num(q.chi2_dof)},
          {"bic", Num(q.bic)},
          {"n_params", q.n_params}};
}

nlohmann::json ParamsJson(const std::vector<FittedParameter>& ps, bool sigma) {
  nlohmann::json j = nlohmann::json::object();
  for (const FittedParameter& p : ps) j[p.key] = Num(sigma ? p.sigma : p.value);
  return j;
}

nlohmann::json Regions(const std::vector<Region>& rs) {
  nlohmann::json j = nlohmann::json::array();
  for (const Region& r : rs)
    j.push_back({{"kind", RegionKindName(r.kind)},
                 {"text", r.text},
                 {"significance", Num(r.significance)}});
  return j;
}

std::string F(double v, int prec = 4) { return FormatSignificant(v, prec); }

void WriteText(const std::string& path, const std::string& text) {
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream o(tmp, std::ios::binary);
    o << text;
    if (!o.flush()) throw InputError(path + ": cannot write");
  });
}

// The residual figure: a map (dims 2), residual against the scan angle (dims 1); nothing for a
// single direction (dims 0: returns why).
void WriteResidualPng(const std::string& path, const ResidualMap& m, const std::string& title,
                      double cmax) {
  if (m.dims == 0) throw InputError("one direction only: no map or profile to draw");
  const std::string base = path + ".gp";
  const bool along_x = m.ny == 1;
  {
    std::ofstream d(base + ".dat");
    for (int j = 0; j < m.ny; ++j) {
      for (int i = 0; i < m.nx; ++i) {
        const double v = m.value[j * m.nx + i];
        const double x = m.ax0 + (i + 0.5) * (m.ax1 - m.ax0) / m.nx,
                     y = m.ay0 + (j + 0.5) * (m.ay1 - m.ay0) / m.ny;
        if (m.dims == 2)
          d << x << " " << y << " " << (std::isnan(v) ? std::string("NaN") : F(v, 6)) << "\n";
        else if (!std::isnan(v))
          d << (along_x ? x : y) << " " << F(v, 6) << "\n";
      }
      if (m.dims == 2) d << "\n";
    }
  }
  std::ostringstream g;
  g << "set terminal pngcairo size 800,700 noenhanced\n"
    << "set output '" << path << ".tmp'\n"
    << "set title '" << title << "'\n";
  if (m.dims == 2) {
    g << "set xlabel 'alpha_x [deg]'\nset ylabel 'alpha_y [deg]'\n"
      << "set cblabel 'residual RMS [sigma]'\nset cbrange [0:" << cmax << "]\n"
      << "set view map\nset palette rgb 33,13,10\n"
      << "set xrange [" << m.ax0 << ":" << m.ax1 << "]\nset yrange [" << m.ay0 << ":" << m.ay1
      << "]\n"
      << "plot '" << base << ".dat' using 1:2:3 with image notitle\n";
  } else {  // a line scan: residual RMS against the angle along it
    g << "set xlabel 'alpha_" << (along_x ? "x" : "y") << " [deg]'\n"
      << "set ylabel 'residual RMS [sigma]'\nset yrange [0:" << 1.1 * cmax << "]\n"
      << "set xrange [" << (along_x ? m.ax0 : m.ay0) << ":" << (along_x ? m.ax1 : m.ay1) << "]\n"
      << "set grid\nplot '" << base
      << ".dat' using 1:2 with linespoints pt 7 notitle, 1 with lines dt 2 title 'noise'\n";
  }
  RunGnuplot(g.str(), path, {base + ".dat"});
}

// The angle-accuracy section of report.md.
std::string AccuracySection(const Diagnosis& d) {
  std::ostringstream m;
  m << "\n## Angle accuracy\n\n";
  if (d.accuracy.computed) {
    m << "Mean angle error of the poly algorithm (odd 7th order, eq. 13-14) over " << d.accuracy.n
      << " fine samples, calibrated on a model's noise-free signals at the recording's sun "
         "vectors:\n\n"
      << "| calibration | applied to | mean error [deg] |\n|---|---|---|\n"
      << "| nominal model | nominal model (what the design promised) | "
      << F(d.accuracy.nominal_predicted) << " |\n"
      << "| nominal model | the recording (what the sensor delivers) | "
      << F(d.accuracy.recording_nominal) << " |\n"
      << "| nominal model | fitted model (does the fit explain it?) | "
      << F(d.accuracy.fitted_predicted) << " |\n"
      << "| fitted model | the recording (recalibrated) | " << F(d.accuracy.recording_recalibrated)
      << " |\n";
    if (std::isfinite(d.accuracy.recording_empirical))
      m << "| nominal model | empirical model (fitted model with the signatures) | "
        << F(d.accuracy.empirical_predicted) << " |\n"
        << "| empirical model | the recording (recalibrated on it) | "
        << F(d.accuracy.recording_empirical) << " |\n";
    m << "\n"
      << "The polynomial has no constant term, so offsets and rotations that the fit finds are not "
         "removed by recalibration alone; the flight software has to subtract them.\n";
    if (!d.accuracy.note.empty()) m << "Note: " << d.accuracy.note << ".\n";
  } else {
    m << d.accuracy.note << "\n";
  }
  return m.str();
}

// A figure line of report.md: the image, or why it was skipped.
std::string Figure(const ReportFigures& figures, const std::string& file, const std::string& alt) {
  for (const auto& [name, why] : figures)
    if (name == file && !why.empty()) return "\nFigure " + file + " skipped: " + why + ".\n";
  return "\n![" + alt + "](" + file + ")\n";
}

// DiagnosisJson's parts.
nlohmann::json SamplesJson(const Diagnosis& d) {
  nlohmann::json j = {{"total", d.samples_total},
                      {"used", d.samples_used},
                      {"skipped", d.samples_skipped},
                      {"skipped_reasons", d.skipped},
                      {"untested", d.untested}};
  if (d.truthless) {
    j["at_field_edge"] = d.at_field_edge;
    j["field_edge_tan"] = Num(d.field_edge_tan);
  }
  return j;
}

nlohmann::json EffectsJson(const std::vector<AddedEffect>& list) {
  nlohmann::json effects = nlohmann::json::array();
  for (const AddedEffect& e : list) {
    nlohmann::json spread = nlohmann::json::object();
    for (const FittedParameter& p : e.params)
      spread[p.key] = {{"half_range", Num(p.model_spread)}, {"variants", p.variants}};
    std::vector<std::string> profiled;
    for (const FittedParameter& p : e.params)
      if (p.profiled) profiled.push_back(p.key);
    effects.push_back({{"name", e.name},
                       {"parameters", ParamsJson(e.params, false)},
                       {"uncertainties", ParamsJson(e.params, true)},
                       {"model_spread", spread},
                       {"profiled", profiled},
                       {"rms_after", Num(e.rms_after_V)},
                       {"chi2_dof_after", Num(e.chi2_dof_after)},
                       {"delta_bic", Num(e.delta_bic)},
                       {"mismatch_removed", Num(e.mismatch_removed)},
                       {"described_gain", Num(e.described_gain)},
                       {"explanation", e.explanation},
                       {"setting", e.setting},
                       {"ambiguous_with", e.ambiguous_with}});
  }
  return effects;
}

nlohmann::json SignaturesJson(const std::vector<SignatureFound>& found) {
  nlohmann::json signatures = nlohmann::json::array();
  for (const SignatureFound& f : found) {
    nlohmann::json channels = nlohmann::json::array();
    for (char c : f.channels) channels.push_back(std::string(1, c));
    signatures.push_back(
        {{"variable", f.variable},
         {"channels", channels},
         {"form", f.form},
         {"common", f.common},
         {"source", f.source},
         {"held_out_removed", Num(f.held_out_removed)},
         {"chi2_dof_held_out_before", Num(f.chi2_dof_held_out_before)},
         {"chi2_dof_held_out_after", Num(f.chi2_dof_held_out_after)},
         {"interleaved",
          {{"held_out_removed", Num(f.held_out_removed_interleaved)},
           {"chi2_dof_held_out_after", Num(f.chi2_dof_held_out_after_interleaved)}}},
         {"validation",
          {{"blocks", f.validation},
           {"count", f.blocks},
           {"computed_on",
            "the used entries, noise sigma and degrees of freedom of the model it was "
            "found on (the final model, or the nominal one when "
            "signatures_replace_partial), as the report's chi2_dof; held_out_removed is "
            "the share of that model's excess chi2 over its dof"}}},
         {"parameters", Num(f.parameters)},
         {"size_V", Num(f.size_V)},
         {"channel_size_V",
          {{"A", Num(f.channel_size_V[0])},
           {"B", Num(f.channel_size_V[1])},
           {"C", Num(f.channel_size_V[2])},
           {"D", Num(f.channel_size_V[3])}}},
         {"text", f.text}});
  }
  return signatures;
}

nlohmann::json RoundsJson(const std::vector<std::vector<CandidateScore>>& list) {
  nlohmann::json rounds = nlohmann::json::array();
  for (const auto& r : list) {
    nlohmann::json jr = nlohmann::json::array();
    for (const CandidateScore& c : r) {
      jr.push_back({{"name", c.name},
                    {"delta_bic", Num(c.delta_bic)},
                    {"screened", c.screened},
                    {"rms_V", Num(c.fit.rms_V)},
                    {"chi2_dof", Num(c.fit.chi2_dof)},
                    {"parameters", ParamsJson(c.params, false)}});
      if (c.screened_on) jr.back()["screened_on_samples"] = c.screened_on;
    }
    rounds.push_back(jr);
  }
  return rounds;
}

}  // namespace

std::string DiagnosisJson(const Diagnosis& d, const ReportFigures& drawn) {
  nlohmann::json j;
  j["recording"] = d.recording;
  j["selection"] = d.selection;
  j["model"] = d.model;
  j["truthless"] = d.truthless;
  j["noise_sigma"] = Num(d.noise_sigma_V);
  j["noise_sigma_V"] = Num(d.noise_sigma_V);
  j["noise_method"] = d.noise_method;
  j["samples"] = SamplesJson(d);
  j["samples_used"] = d.samples_used;
  j["samples_skipped"] = d.samples_skipped;
  j["baseline"] = Quality(d.baseline);
  j["baseline"]["G_V"] = Num(d.G_baseline.value);
  j["baseline"]["G_V_sigma"] = Num(d.G_baseline.sigma);
  j["explained"] = d.explained;
  j["effects"] = EffectsJson(d.effects);
  j["partial"] = EffectsJson(d.partial);
  j["unexplained"] = Regions(d.explained ? std::vector<Region>{} : d.regions_after);
  j["pattern"] = d.pattern;
  nlohmann::json rejected = nlohmann::json::array();
  for (const RejectedCandidate& r : d.rejected)
    rejected.push_back({{"name", r.name},
                        {"reason", r.reason},
                        {"delta_bic", Num(r.delta_bic)},
                        {"mismatch_removed", Num(r.mismatch_removed)},
                        {"preferred", r.preferred},
                        {"parameters", ParamsJson(r.params, false)}});
  j["rejected"] = rejected;
  nlohmann::json not_tried = nlohmann::json::array();
  for (const auto& [name, why] : d.not_tried)
    not_tried.push_back({{"name", name}, {"reason", why}});
  j["not_tried"] = not_tried;
  j["fit_notes"] = d.fit_notes;
  j["signatures"] = SignaturesJson(d.signatures);
  j["signatures_replace_partial"] = d.signatures_replace_partial;
  j["classification"] = d.classification;
  nlohmann::json figures = nlohmann::json::object();
  for (const auto& [name, why] : drawn) figures[name] = why.empty() ? "written" : "skipped: " + why;
  j["figures"] = figures;
  j["ambiguous"] = d.ambiguous;
  j["regions"] = Regions(d.regions);
  j["regions_after"] = Regions(d.regions_after);
  j["final"] = Quality(d.final);
  j["final"]["G_V"] = Num(d.G_final.value);
  j["final"]["G_V_sigma"] = Num(d.G_final.sigma);
  j["candidates_by_round"] = RoundsJson(d.rounds);
  // What each stage used (deterministic: the wall times are in the command's summary).
  nlohmann::json stages = nlohmann::json::array();
  for (const StageCost& c : d.cost) stages.push_back({{"stage", c.stage}, {"samples", c.samples}});
  j["stages"] = stages;
  j["angle_accuracy"] = {
      {"computed", d.accuracy.computed},
      {"note", d.accuracy.note},
      {"nominal_model_predicts_deg", Num(d.accuracy.nominal_predicted)},
      {"recording_with_nominal_calibration_deg", Num(d.accuracy.recording_nominal)},
      {"fitted_model_predicts_deg", Num(d.accuracy.fitted_predicted)},
      {"recording_recalibrated_on_fitted_model_deg", Num(d.accuracy.recording_recalibrated)},
      {"empirical_model_predicts_deg", Num(d.accuracy.empirical_predicted)},
      {"recording_recalibrated_on_empirical_model_deg", Num(d.accuracy.recording_empirical)},
      {"fine_samples", d.accuracy.n}};
  j["verdict"] = d.verdict;
  return j.dump(2) + "\n";
}

namespace {
// What each stage of the run used (deterministic, as the whole report: the wall times and the
// peak memory go to the command's summary on stderr, DiagnosisCostSummary).
std::string CostSection(const Diagnosis& d) {
  std::ostringstream m;
  m << "\n## Stages\n\nEvery stage of the run and the samples its fits used (the wall times are in "
       "the command's summary).\n\n| stage | samples |\n|---|---|\n";
  for (const StageCost& c : d.cost)
    m << "| " << c.stage << " | " << (c.samples ? std::to_string(c.samples) : "") << " |\n";
  return m.str();
}

// A named effect's line of report.md's effects list: its physics, its share, how it was found and
// what it is ambiguous with.
std::string EffectLine(const AddedEffect& e) {
  std::ostringstream m;
  m << "- **" << e.name << "**: " << e.explanation << "; removes " << F(100 * e.mismatch_removed, 3)
    << " % of the nominal model's mismatch.";
  if (e.described_gain > 0)
    m << " Found beside the description of what is left: with it the described score (held-out "
         "chi^2 plus ln M per parameter, each model with its own signatures) falls by "
      << F(e.described_gain, 3) << ".";
  if (!e.ambiguous_with.empty()) {
    m << " Ambiguous: ";
    for (size_t k = 0; k < e.ambiguous_with.size(); ++k)
      m << (k ? ", " : "") << e.ambiguous_with[k];
    m << " explain(s) the data almost as well (BIC within the ambiguity margin); the data "
         "cannot tell them apart, so both are named.";
  }
  m << "\n";
  return m.str();
}

}  // namespace

std::string DiagnosisCostSummary(const Diagnosis& d, size_t slowest) {
  double total = 0;
  for (const StageCost& c : d.cost) total += c.seconds;
  std::vector<const StageCost*> by_time;
  for (const StageCost& c : d.cost) by_time.push_back(&c);
  std::stable_sort(by_time.begin(), by_time.end(),
                   [](const StageCost* a, const StageCost* b) { return a->seconds > b->seconds; });
  std::ostringstream m;
  m << F(total, 3) << " s, peak memory " << F(d.peak_memory_MB, 3) << " MB; slowest stages:";
  for (size_t i = 0; i < by_time.size() && i < slowest; ++i)
    m << (i ? "," : "") << " " << by_time[i]->stage << " " << F(by_time[i]->seconds, 3) << " s";
  return m.str();
}

std::string DiagnosisMarkdown(const Diagnosis& d, const ReportFigures& figures) {
  std::ostringstream m;
  m << "# Diagnosis of " << d.recording << "\n\n"
    << (d.selection.empty() ? "" : "Rows: " + d.selection + "\n\n") << "Nominal model: " << d.model
    << (d.truthless ? " (truthless mode: no sun vectors used)" : "") << "\n\n## Verdict\n\n"
    << d.verdict << "\n\n";
  m << "## Data and noise\n\n"
    << d.samples_used << " samples used of " << d.samples_total << "; " << d.samples_skipped
    << " rows skipped";
  if (!d.skipped.empty()) m << " (first: " << d.skipped.front() << ")";
  m << ".\nNoise sigma = " << F(1e3 * d.noise_sigma_V) << " mV per channel, estimated from the "
    << "data: " << d.noise_method << ".\n\n";
  m << "## Where the nominal model disagrees\n\n";
  m << "Baseline (nominal model, only G fitted: G = " << F(d.G_baseline.value, 6) << " ± "
    << F(d.G_baseline.sigma, 2) << " V): residual RMS " << F(1e3 * d.baseline.rms_V)
    << " mV, chi2/dof " << F(d.baseline.chi2_dof) << ".\n\n";
  if (d.regions.empty()) m << "No region has residuals above the noise.\n";
  for (const Region& r : d.regions) m << "- " << r.text << "\n";
  m << Figure(figures, "residuals_before.png", "residuals before");
  const std::vector<AddedEffect>& named = d.explained ? d.effects : d.partial;
  if (d.explained) {
    m << "\n## What physics is missing\n\n";
    if (named.empty()) m << "Nothing: no candidate improves the BIC significantly.\n";
  } else {
    m << "\n## Not explained\n\nNo combination of library effects with plausible parameters fits "
         "the recording to the noise. What the data look like: "
      << d.pattern << ".\n\n";
    if (!named.empty()) m << "Partial explanations (named for what they remove, not as found):\n\n";
  }
  m << "| step | effect | parameters (± 1 sigma) | residual RMS [mV] | chi2/dof | delta BIC |\n"
    << "|---|---|---|---|---|---|\n"
    << "| 0 | baseline (G) | G_V = " << F(d.G_baseline.value, 6) << " | "
    << F(1e3 * d.baseline.rms_V) << " | " << F(d.baseline.chi2_dof) << " | |\n";
  for (size_t i = 0; i < named.size(); ++i) {
    const AddedEffect& e = named[i];
    m << "| " << i + 1 << " | " << e.name << " | " << e.setting
      << (e.setting.empty() || e.params.empty() ? "" : ", ");
    for (size_t k = 0; k < e.params.size(); ++k)
      m << (k ? ", " : "") << e.params[k].key << " = " << F(e.params[k].value, 5) << " ± "
        << F(e.params[k].sigma, 2) << (e.params[k].profiled ? " (profiled)" : "")
        << (e.params[k].variants > 0
                ? " (model choice: ± " + F(e.params[k].model_spread, 2) + " over " +
                      std::to_string(e.params[k].variants) + " variants as good)"
                : "");
    m << " | " << F(1e3 * e.rms_after_V) << " | " << F(e.chi2_dof_after) << " | "
      << F(e.delta_bic, 5) << " |\n";
  }
  m << "\nParameters in the table are those of the final fit (all effects refitted together).";
  bool any_profiled = false;
  for (const AddedEffect& e : named)
    for (const FittedParameter& p : e.params) any_profiled |= p.profiled;
  if (any_profiled)
    m << " A \"profiled\" sigma is where chi^2 rises by 1 with that parameter held and the rest, "
         "the directions included, fitted again: the directions absorb most of its effect, and "
         "there the fit's curvature overstates what the data fix.";
  m << "\n\n";
  for (const AddedEffect& e : named) m << EffectLine(e);
  if (!d.rejected.empty()) {
    m << "\nBest library fits, rejected (the data favour them, but they cannot be the cause):\n\n";
    for (const RejectedCandidate& r : d.rejected)
      m << "- " << r.name << ": " << r.reason << " (delta BIC " << F(r.delta_bic, 4) << ")\n";
  }
  if (!d.not_tried.empty()) {
    m << "\nNot tried on this recording:\n\n";
    for (const auto& [name, why] : d.not_tried) m << "- " << name << ": " << why << "\n";
  }
  if (!d.signatures.empty()) {
    m << "\nWhat the library leaves, modelled from the data (chosen and scored on held-out "
         "samples; docs/diagnosis_signatures.md):\n\n";
    for (const SignatureFound& f : d.signatures)
      m << "- " << f.variable << ", " << f.form << ", channels " << f.channels << ": " << f.text
        << " (held out on " << f.blocks << " " << f.validation << ": removes "
        << F(100 * f.held_out_removed, 3) << " % of the excess, chi2/dof "
        << F(f.chi2_dof_held_out_before, 4) << " -> " << F(f.chi2_dof_held_out_after, 4)
        << "; on interleaved blocks " << F(100 * f.held_out_removed_interleaved, 3) << " %, -> "
        << F(f.chi2_dof_held_out_after_interleaved, 4) << ")\n";
    m << Figure(figures, "signature.png", "the winning signature");
  }
  if (!d.fit_notes.empty()) {
    m << "\nFits that did not converge (their figures are where the solver stopped):\n\n";
    for (const std::string& n : d.fit_notes) m << "- " << n << "\n";
  }
  if (!d.rounds.empty()) {
    m << "\nCandidates tried in the first round (delta BIC, higher is better):";
    for (const CandidateScore& c : d.rounds[0])
      m << " " << c.name << " " << F(c.delta_bic, 4)
        << (c.screened ? " (predicted, not fitted)" : "") << ";";
    m << "\n";
  }
  m << "\n## After\n\nFinal residual RMS " << F(1e3 * d.final.rms_V) << " mV, chi2/dof "
    << F(d.final.chi2_dof) << " (G = " << F(d.G_final.value, 6) << " ± " << F(d.G_final.sigma, 2)
    << " V).\n";
  if (d.regions_after.empty()) m << "No region has residuals above the noise any more.\n";
  for (const Region& r : d.regions_after) m << "- " << r.text << "\n";
  m << Figure(figures, "residuals_after.png", "residuals after");
  if (!d.signatures.empty()) {
    m << "\nWith the signatures as an empirical effect (`[effects.empirical]` in fitted.toml):\n";
    m << Figure(figures, "residuals_signature.png", "residuals with the signatures");
  }
  m << AccuracySection(d);
  m << CostSection(d);
  m << "\nThe fitted model is `fitted.toml`; `quadsun simulate fitted.toml` reproduces the "
       "recording's samples with it"
    << (d.signatures.empty() ? "" : ", the signatures included as `[effects.empirical]`") << ".\n";
  return m.str();
}

// The winning signature's function: a curve per function over its variable, or a map over the
// direction; in mV when additive, in % of the model when multiplicative.
void WriteSignaturePng(const std::string& path, const SignatureFound& f) {
  const bool rel = f.form == "multiplicative";
  const double unit = rel ? 100 : 1e3;
  const std::string what = std::string(rel ? "relative residual [%]" : "residual [mV]");
  const std::string base = path + ".gp";
  std::ostringstream g;
  g << "set terminal pngcairo size 800,600 noenhanced\n"
    << "set output '" << path << ".tmp'\n"
    << "set title '" << f.form << " on " << f.channels << ", a function of " << f.variable
    << " (held out: removes " << F(100 * f.held_out_removed, 3) << " % of the excess)'\n";
  {
    std::ofstream d(base + ".dat");
    if (!f.map.value.empty()) {  // a direction signature (a ResidualMap's dims is 2 by default)
      const ResidualMap& m = f.map;
      double a = 1e-9;  // a colour scale centred on 0: white where nothing is left
      for (double v : m.value) a = std::max(a, std::abs(unit * v));
      g << "set cbrange [" << -a << ":" << a << "]\n";
      for (int j = 0; j < m.ny; ++j) {
        for (int i = 0; i < m.nx; ++i)
          d << m.ax0 + (i + 0.5) * (m.ax1 - m.ax0) / m.nx << " "
            << m.ay0 + (j + 0.5) * (m.ay1 - m.ay0) / m.ny << " "
            << F(unit * m.value[j * m.nx + i], 6) << "\n";
        d << "\n";
      }
      g << "set xlabel 'alpha_x [deg]'\nset ylabel 'alpha_y [deg]'\nset cblabel '" << what
        << "'\nset view map\nset palette defined (-1 'blue', 0 'white', 1 'red')\n"
        << "set xrange [" << m.ax0 << ":" << m.ax1 << "]\nset yrange [" << m.ay0 << ":" << m.ay1
        << "]\nplot '" << base << ".dat' using 1:2:3 with image notitle\n";
    } else {
      for (size_t q = 0; q < f.x.size(); ++q) {
        d << F(f.x[q], 8);
        for (const auto& [label, y] : f.curves) d << " " << F(unit * y[q], 6);
        d << "\n";
      }
      g << "set xlabel '" << f.x_label << "'\nset ylabel '" << what << "'\nset grid\nplot";
      for (size_t c = 0; c < f.curves.size(); ++c)
        g << (c ? "," : "") << " '" << base << ".dat' using 1:" << c + 2
          << " with lines lw 2 title '" << f.curves[c].first << "'";
      g << "\n";
    }
  }
  RunGnuplot(g.str(), path, {base + ".dat"});
}

ReportFigures WriteDiagnosisReport(const std::string& dir, const Diagnosis& d) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir + ": cannot create the report directory (" + ec.message() + ")");
  ReportFigures figures;
  // A figure that cannot be drawn never loses the diagnosis: the report says which and why. Each
  // map has its own colour scale (a shared one left the after-map of a gross misfit blank).
  auto figure = [&](const std::string& name, const ResidualMap& m, const std::string& title) {
    double cmax = 3;
    for (double v : m.value)
      if (std::isfinite(v)) cmax = std::max(cmax, v);
    try {
      WriteResidualPng(dir + "/" + name, m, title, cmax);
      figures.push_back({name, ""});
    } catch (const InputError& e) {
      figures.push_back({name, e.what()});
    }
  };
  figure("residuals_before.png", d.map_before, "residual RMS / sigma, nominal model");
  figure("residuals_after.png", d.map_after, "residual RMS / sigma, fitted model");
  if (!d.signatures.empty()) {
    figure("residuals_signature.png", d.map_signature,
           "residual RMS / sigma, with the signatures (empirical model)");
    try {
      WriteSignaturePng(dir + "/signature.png", d.signatures[0]);
      figures.push_back({"signature.png", ""});
    } catch (const InputError& e) {
      figures.push_back({"signature.png", e.what()});
    }
  }
  Scenario fitted = d.fitted;
  WriteText(dir + "/fitted.toml", "# Fitted by quadsun diagnose from " + d.recording +
                                      (d.selection.empty() ? "" : ", rows " + d.selection) + "\n" +
                                      ScenarioToToml(fitted));
  WriteText(dir + "/report.md", DiagnosisMarkdown(d, figures));
  WriteText(dir + "/report.json", DiagnosisJson(d, figures));  // last: its presence means complete
  return figures;
}

}  // namespace quadsun
