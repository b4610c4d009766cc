// quadsun geometry --spot-x X --spot-y Y --diameter D --element-size S --gap G
// Prints the ten piece areas of a round spot as JSON: a quick design check.
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "geometry/disc_area.h"
#include "sim/io/errors.h"

namespace quadsun::cli {

Action AddGeometry(CLI::App& app) {
  struct Opts {
    double x = 0, y = 0, d = 1.0, s = 1.45, g = 0.1;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* sub = app.add_subcommand("geometry", "Areas of a round spot on the detector, as JSON");
  sub->add_option("--spot-x", o->x, "Spot centre x, detector frame [mm]")->required();
  sub->add_option("--spot-y", o->y, "Spot centre y, detector frame [mm]")->required();
  sub->add_option("--diameter", o->d, "Spot diameter [mm]")->required();
  sub->add_option("--element-size", o->s, "Element side [mm]")->default_val(1.45);
  sub->add_option("--gap", o->g, "Gap width [mm]")->default_val(0.1);
  return [o]() {
    if (!std::isfinite(o->x) || !std::isfinite(o->y))
      throw InputError("--spot-x/--spot-y must be finite");
    if (!(std::isfinite(o->d) && o->d > 0)) throw InputError("--diameter must be finite and > 0");
    const DetectorLayout L{o->s, o->g};
    if (const std::string m = L.Validate(); !m.empty())
      throw InputError(m.find("element_size") != std::string::npos
                           ? "--element-size must be finite and > 0"
                           : "--gap must be finite and >= 0");
    const double r = 0.5 * o->d;
    const SpotPieces p = DiscPieces(o->x, o->y, r, L);
    nlohmann::ordered_json j;
    j["units"] = "mm^2";
    j["spot_area"] = DiscArea(r);
    for (int i = 0; i < 4; ++i) j["elements"][PieceName(Piece(i))] = p.Element(i);
    const char* gaps[5] = {"AB", "BC", "CD", "DA", "ABCD"};
    for (int i = 0; i < 5; ++i) j["gaps"][gaps[i]] = p.area_mm2[4 + i];
    j["outside"] = p[Piece::kOutside];
    j["sum"] = p.Sum();
    std::cout << j.dump(2) << "\n";
    return 0;
  };
}

}  // namespace quadsun::cli
