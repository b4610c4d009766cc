#pragma once
// The rules library rows carry (Candidate's hooks, sim/diagnosis/model/library.h), written once here
// and named by the rows of sim/diagnosis/model/library.cpp.
#include <functional>
#include <string>
#include <vector>

#include "sim/diagnosis/model/library.h"

namespace quadsun::diagnosis {

// not_tried: a temperature effect needs a temp_C column.
std::string NeedsTemperature(const SensorConfig& nominal, const RecordingFacts& f);
// not_tried: an orbit law needs time stamps spanning `periods` periods of the nominal stray
// light's period_s (the period itself is fitted only over two).
std::function<std::string(const SensorConfig&, const RecordingFacts&)> SpansOrbits(int periods);
// not_tried: the polarity is not a candidate when the recording was inverted on reading.
std::string NotWhenInvertedOnReading(const SensorConfig& nominal, const RecordingFacts& f);

// not_tried, for every row under a PSD nominal (models/detector.h): a row of the quadrant's gaps
// or element size ("a PSD has no gaps between elements"), or one that reshapes the spot (the PSD's
// moments are the disc's closed form). Empty otherwise.
std::string NotOnAPsd(const SensorConfig& nominal, const Candidate& e);

// implausible: stray light adds light, p(t) >= -2 sigma at every recorded time.
std::string PedestalNonNegative(const FittedEffect& e);
// implausible: an angular response's transmission within 1 +- 0.3 at every recorded direction.
std::string TransmissionNearOne(const FittedEffect& e);

// alternatives: the output as designed or inverted on the reference (the row's parameter).
std::vector<Alternative> Polarities(const SensorConfig& nominal, bool truthless);
// alternatives: the 24 orders of the channels, identity (the switch off) first; truthless, one per
// class a free direction can tell apart (the others differ from it by a rotation or reflection of
// the square, which a free sun path absorbs).
inline constexpr const char* kMappingKey = "effects.channel_swap.mapping";
std::vector<Alternative> HarnessOrders(const SensorConfig& nominal, bool truthless);
// alternatives: the nominal quadrant photodiode, or each PSD type (models/detector.h; the duo- and
// tetra-lateral types as one: their outputs differ by a factor of 2, which G absorbs) over the
// quadrant's outline (active side 2 (g/2 + s)), its resistance length the row's parameter. None
// truthless: a free direction's start (the quadrant's ratios) does not hold for a PSD.
std::vector<Alternative> DetectorFamilies(const SensorConfig& nominal, bool truthless);
// The other families of a PSD nominal: a quadrant photodiode over the PSD's outline (the nominal's
// gap, the elements (side - gap) / 2), and the other PSD type (pin-cushion or lateral; truth mode).
std::vector<Alternative> FamiliesOfAPsd(const SensorConfig& nominal, bool truthless);
// not_tried: the detector family is an alternative of a quadrant nominal only; the PSD's own
// rows (resistance length, distortion) are tried under a PSD nominal only.
std::string OnlyForAQuadrant(const SensorConfig& nominal, const RecordingFacts& f);
std::string OnlyForAPsd(const SensorConfig& nominal, const RecordingFacts& f);

}  // namespace quadsun::diagnosis
