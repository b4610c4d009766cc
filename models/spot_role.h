#pragma once
// How an effect switch enters the spot, declared by every parameter struct of the effect table
// (models/effects.h) as `static constexpr SpotRole kSpotRole`. The vectorised path of SimulateMany
// and NoiselessSignalsMany (models/sensor_model.cpp) serves a round pinhole whose spot is a disc of
// the hole's size at the centre SpotCentre_D gives, through the batch area kernel; it is taken
// only while no kShapesSpot switch changes the spot (ShapesSpot()), so a new optics effect cannot
// be ignored by it silently: it must say which role it has to compile.
namespace quadsun {

enum class SpotRole {
  kNone,       // acts after the spot: irradiance (served by the fast path's factor) or electronics
  kMovesSpot,  // moves the spot's centre only, through SpotCentre_D: served by the fast path
  kShapesSpot  // changes the spot's shape or averages over spots: bool ShapesSpot() const says
               // when it does, and the per-point path (EvaluateOptics) is taken then
};

}  // namespace quadsun
