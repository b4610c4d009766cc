#pragma once
// Truthless signatures: the directions re-solved with signatures in the model, the Resolve that
// FindSignatures takes (sim/diagnosis/signature/signature.h) for the fit's data.
#include "sim/diagnosis/fit/problem.h"
#include "sim/diagnosis/signature/signature.h"

namespace quadsun::diagnosis {

// The Resolve of truthless data d under `model` (the fitted model without noise and ADC, G
// given): the nuisance solved by the fit's own direction solver (SolveNuisance: fine samples by
// their signals within Data::tan_bound, placed coarse ones on their path) under `model` with the
// signatures as its empirical effect, from the directions of `from`; `like` gives the settings of
// the data returned (its y, use, t, T, sigma, reference and dof). With a channel left out, each
// sample keeps the best of three starts by its other entries' chi^2: `from`'s direction, the
// ratios' start with that channel read as dark (StartDirection), and the boresight -- a dead
// channel pulls a direction solved with it far from where the others put it, beyond the basin of
// a local solve. Nothing (no re-solve) for signatures with the rate variable (the direction
// solves have no time series to take rates along). d must outlive the Resolve.
Resolve MakeResolve(const Data& d, const SensorConfig& model, const SignatureData& like);

// SignatureData::light of data d under `model` at directions q: G dm/dG per entry, by a forward
// difference of 10^-4 in G (the model's expected values, ADC expectation included).
std::vector<Channels> LightResponse(const Data& d, const SensorConfig& model, const Nuisance& q);

}  // namespace quadsun::diagnosis
