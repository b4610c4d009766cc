#pragma once
// HDF5 creation helpers shared by the writers. HDF5 stamps every object with modification times by
// default; quadsun switches them off so that a file is a pure function of its inputs (1, 2 or 4
// threads, today or tomorrow: byte-identical). The one timestamp is the root attribute
// created_utc written by WriteHdf5File (sim/io/files.h), honouring SOURCE_DATE_EPOCH.
#include <H5Cpp.h>

#include <string>

namespace quadsun {

// A dataset creation property list without object times (add chunking / filters to it as needed).
H5::DSetCreatPropList NoTimesDataset();
// A group without object times.
H5::Group CreateGroupNoTimes(H5::Group& parent, const std::string& name);

}  // namespace quadsun
