#pragma once
// The empirical effect: one or two signatures that the diagnosis modelled from a recording's
// residual (sim/diagnosis/signature/signature.h), applied by the forward model as a switch like any other,
// so that `quadsun simulate fitted.toml` reproduces the improved model.
//
// Stage 2c of the electronics (models/electronics.h), after the wiring and before the noise: with
// V_i the recorded signal of channel i so far (noiseless) and L_i = V_i - V_0 its part that follows
// the light (V_0 the reference of an inverted output, models/electronics.h stage 2b; 0 without
// one: an inverting front end subtracts the light from its reference, so a lamp 10 % brighter
// moves V_i by 10 % of L_i, not of V_i), every channel gets the common relative gain the signatures
// were fitted with, V_i += scale L_i, and each term adds
//   additive:        V_i += f_i(x_i)            [V]
//   multiplicative:  V_i += L_i f_i(x_i)        (f a fraction of the light's signal)
// where x is evaluated on the signals before any term (so two terms add, as the diagnosis fitted
// the second on what the first left):
//   level          x_i = V_i, the channel's own signal [V]
//   direction      x = (tan alpha_x, tan alpha_y) = (s_x / s_z, s_y / s_z) of the sun vector s
//   time           x = t [s]
//   temperature    x = T [deg C]
//   rate           x_i = dV_i/dt [V/s], central differences of the noiseless signals along the
//                  attitude set's time series (one-sided at its ends; 0 without time stamps):
//                  the sweep fills it (sim/pipeline/sweep.h), a single sample cannot know it
//   other_channel  x = V_j, the signal of channel j = `source`
// f is a uniform cubic B-spline with nb coefficients on [range[0], range[1]], x clamped to the range
// (direction: the tensor product of two, nb per axis, the second axis on [range[2], range[3]],
// coefficient (a, b) at a * nb + b). `values` holds the coefficients function after function: one
// function for all `channels` when `common`, else one per listed channel in the order listed; nb
// follows from its length.
#include <array>
#include <string>
#include <vector>

#include "models/conditions.h"
#include "models/spot_role.h"

namespace quadsun {

// One signature of the empirical effect. `variable` empty: the term is not used (its other keys
// are then only checked for finite numbers).
struct EmpiricalTerm {
  std::string variable = "level";  // level | direction | time | temperature | rate | other_channel
  std::string form = "additive";   // additive | multiplicative
  std::string channels = "A";      // the channels it applies to, letters A-D, e.g. "C" or "ABCD"
  bool common = false;             // one function shared by its channels (else one each)
  std::string source;              // other_channel: the channel whose signal is x, e.g. "B"
  std::vector<double> range{0.0, 1.0};             // of x (direction: 4 values, tan alpha_x then y)
  std::vector<double> values{0.0, 0.0, 0.0, 0.0};  // B-spline coefficients [V, or 1]
};

// A term that is not used (variable empty).
inline EmpiricalTerm UnusedEmpiricalTerm() {
  EmpiricalTerm t;
  t.variable.clear();
  return t;
}

struct EmpiricalParams {  // switch empirical
  bool enabled = false;
  double scale = 0;  // common relative gain, > -1 (the diagnosis refits G with each signature)
  EmpiricalTerm first;
  EmpiricalTerm second = UnusedEmpiricalTerm();  // a second signature (keys with the suffix _2)
  static constexpr const char* kName = "empirical";
  static constexpr SpotRole kSpotRole = SpotRole::kNone;
  template <class V>
  void Fields(V&& v) {
    v("enabled", enabled, "");
    v("scale", scale, "");
    TermFields(v, first, kKeys[0]);
    TermFields(v, second, kKeys[1]);
  }

 private:
  struct Keys {
    const char *variable, *form, *channels, *common, *source, *range, *values;
  };
  static constexpr Keys kKeys[2] = {
      {"variable", "form", "channels", "common", "source", "range", "values"},
      {"variable_2", "form_2", "channels_2", "common_2", "source_2", "range_2", "values_2"}};
  template <class V>
  static void TermFields(V& v, EmpiricalTerm& t, const Keys& k) {
    v(k.variable, t.variable, "");
    v(k.form, t.form, "");
    v(k.channels, t.channels, "");
    v(k.common, t.common, "");
    v(k.source, t.source, "");
    v(k.range, t.range, "");
    v(k.values, t.values, "V");
  }
};

// The first violated constraint ("effects.empirical.values_2 must ..."), or empty.
std::string ValidateEmpirical(const EmpiricalParams& p);
// Whether a used term's variable is `rate` (the sweep must then fill Conditions::rate_V_s).
bool EmpiricalUsesRate(const EmpiricalParams& p);
// Stage 2c (see the header comment), reference_V the V_0 above; does nothing with the switch off.
void ApplyEmpirical(const EmpiricalParams& p, const SampleInputs& in, Channels& V,
                    double reference_V = 0);
// Function f (index into the term's functions) of a valid term at x (direction: at (x, x2)).
double EmpiricalTermFunction(const EmpiricalTerm& t, int f, double x, double x2 = 0);
// The rate term's definition: the time derivative of signals V along time stamps t (n each) by
// central differences, one-sided at the ends, 0 where the times do not advance; all 0 when t is
// empty or n < 3. The sweep (sim/pipeline/sweep.h), the diagnosis' signatures and its accuracy use it.
std::vector<Channels> SignalRatesAlong(const std::vector<Channels>& V,
                                       const std::vector<double>& t);
// The uniform cubic B-spline basis of nb >= 4 functions on [lo, hi], x clamped: the four functions
// j..j+3 not zero at x in b[0..3]; returns j. (The diagnosis' signature fits use the same basis.)
int CubicBsplineBasis(double x, double lo, double hi, int nb, double* b);

}  // namespace quadsun
