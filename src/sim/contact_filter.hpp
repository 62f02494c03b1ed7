#pragma once
// Which geoms touch: MuJoCo's contype/conaffinity rule, with the sleep state of each body read from
// mjData instead of mjModel. MuJoCo 2.2.2 has no per-data collision mask, and the model is constant data
// (several SimRobots may step in different threads), so the sleep flags live in mjData::userdata, one
// per body (<size nuserdata> of the generated scene), and a global contact filter callback reads them.

#include <mujoco/mujoco.h>

namespace pickahead::sim {

// Collision bits of the generated scene. Every geom has contype `contact_bit_awake`; the static geoms
// (floor, walls) have conaffinity `contact_bit_awake`, objects and the gripper `contact_bit_awake |
// contact_bit_sleeper`. The geoms of a sleeping object count as contype `contact_bit_sleeper` and
// conaffinity 0: they touch the gripper and awake objects, but neither the static geoms nor each other.
inline constexpr int contact_bit_awake = 1;
inline constexpr int contact_bit_sleeper = 2;
inline constexpr int conaffinity_touching_sleepers = contact_bit_awake | contact_bit_sleeper;

// The mjcb_contactfilter callback (1: no contact). A callback replaces all of MuJoCo 2.2.2's own geom
// pair filter, so this one repeats it: the bit test, no contacts within one welded body, none between a
// body and its parent. A model without sleep flags (nuserdata other than nbody) is filtered exactly as
// MuJoCo would.
int sleep_aware_contact_filter(const mjModel* model, mjData* data, int geom1, int geom2);

bool body_asleep(const mjModel* model, const mjData* data, int body);
// Requires a model with sleep flags (nuserdata == nbody).
void set_body_asleep(mjData* data, int body, bool asleep);

}  // namespace pickahead::sim
