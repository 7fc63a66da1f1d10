// What a checkpoint's state must satisfy before the engine may touch it:
// array lengths that agree, indices in range, ordered CSR offsets, masses and
// contact constants that the spheres and the config give. Each failure is a
// CheckpointError "corrupt checkpoint" naming the file. Internal.
#pragma once

#include <string>

#include "checkpoint/checkpoint.hpp"
#include "checkpoint/detail/checkpoint_schema.hpp"

namespace vt {

[[noreturn]] void corrupt(const std::string& path, const std::string& why);

// Everything that must agree for the state to be usable without crashing.
void check_consistency(const Checkpoint& c, const SphereMasses& masses, const std::string& path);

// Alike spheres' slots share their constants (contacts.hpp). The file holds
// them per slot, and every one must be the shared value; the per-slot copies
// are then freed.
void share_alike_constants(Checkpoint& c, const std::string& path);

// What every reader does with the parts it read, from the HDF5 file or from
// the sandboxed reader's stream (which it does not trust either): the stored
// config parsed and matched with its hash, the neighbour list restored, the
// checks above, the constants shared. Takes the state and the neighbour
// list out of `parts`; the labels stay.
Checkpoint checked_checkpoint(CheckpointParts& parts, const std::string& path);

}  // namespace vt
