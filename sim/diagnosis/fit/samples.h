#pragma once
// The recording as the fit sees it: the refusals of recordings that cannot be diagnosed, and the
// choice of the samples (and entries) the fit uses (sim/diagnosis/diagnosis.h).
#include <functional>
#include <string>
#include <vector>

#include "sim/diagnosis/diagnosis.h"
#include "sim/diagnosis/fit/problem.h"

namespace quadsun::diagnosis {

// " (n rows skipped; first: ...)" when the reader skipped rows, else empty.
std::string SkippedNote(const Recording& rec);

// Refuses (InputError) a recording that is dark (no channel above DarkLevel_V(G0) in any row) or
// saturated throughout (over 95 % of the lit rows with a channel at the largest recorded value,
// within 0.2 % and 2 lsb). Returns the largest recorded value.
double CheckRecording(const Recording& rec, double G0, double lsb);

// The noise sigma before quantisation that the sample selection needs: --noise when given; truth
// mode, a provisional 2 mV (estimated from the data later); truthless, the nominal model's noise
// switch (InputError without one).
double ProvisionalSigma(const Scenario& nominal, const DiagnosisOptions& opt);

// The light behind recorded values (identity unless a wiring fault was found: an inverted output).
using LightOf = std::function<Channels(const Channels&)>;

// Fills d with the samples the fit uses (truthless: those with at least three channels, four with
// fit_intensity, above lit_V, and, with time stamps, the others with light placed on the direction
// path of their pass, sim/diagnosis/fit/path.h).
void SelectSamples(const Recording& rec, const DiagnosisOptions& opt, double lit_V, Data& d,
                   const LightOf& light = {});

// At most n of the samples that fix their own direction, evenly spaced (settings kept).
Data Subsample(const Data& d, size_t n);
// The samples `keep` (indices into d, ascending) with d's settings. Truthless with direction
// paths: kept coarse samples keep their flag and weights, the passes are renumbered to the kept
// samples; a coarse sample must be kept with the fine samples of its pass (WholePasses).
Data SubsampleAt(const Data& d, const std::vector<size_t>& keep);
// The fine samples of `keep` and whole passes (every fine and coarse sample of a pass, so that the
// coarse ones are placed as in d), about `budget` samples of them: half the passes with the
// brightest coarse samples, the brightest first, the rest evenly spaced in recording order.
// Ascending indices; deterministic.
std::vector<size_t> WholePasses(const Data& d, const std::vector<size_t>& keep, size_t budget);

// At most n samples (fewer where the parts overlap) that keep what identifies the candidates, for
// the screening of a selection round (sim/diagnosis/select/selection.cpp), none chosen for its own
// residual (which would reward any parameter that bends to the chosen samples' noise): five
// eighths evenly spaced in recording order (time, temperature and the field covered alike), an
// eighth the brightest (largest channel: saturation, crosstalk, gains), an eighth farthest off axis
// (`directions`: the field's edge) and an eighth from the direction cells where the current model
// misses most (`misfit`, each sample's chi^2, averaged over a 16 x 16 grid of the field: the
// regions the locator flags). Ascending indices; deterministic.
std::vector<size_t> ScreeningSamples(const Data& d, const std::vector<double>& misfit,
                                     const std::vector<Eigen::Vector3d>& directions, size_t n);

}  // namespace quadsun::diagnosis
