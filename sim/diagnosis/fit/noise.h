#pragma once
// The noise sigma of a recording, from the data (sim/diagnosis/diagnosis.h, step 1).
#include <string>
#include <vector>

#include "sim/diagnosis/fit/problem.h"

namespace quadsun::diagnosis {

double Median(std::vector<double> a);

// Pooled variance of the residuals y - model at repeated sun vectors (channels whose mean is below
// dark_V left out when the ADC clips them); 0 when fewer than 10 sun vectors repeat. `method` says
// how, in words. The residuals, not the signals: a repeat under other conditions (another
// temperature, another orbit phase) differs by what the model of those conditions explains.
double RepeatSigma(const Data& d, const std::vector<Channels>& model, double dark_V,
                   std::string& method);

// Second differences d_k = r_{k-1} - 2 r_k + r_{k+1} of the residuals y - model along the
// recording's order (triples with uneven or large steps left out): the variance of the d within 4
// MAD scales, corrected for the truncation, / 6. 0 when fewer than 20 triples.
double SecondDifferenceSigma(const Data& d, const std::vector<Channels>& model, double dark_V,
                             std::string& method);

}  // namespace quadsun::diagnosis
