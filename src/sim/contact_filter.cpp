#include "contact_filter.hpp"

namespace pickahead::sim {

namespace {

bool has_sleep_flags(const mjModel* model) { return model->nuserdata == model->nbody; }

}  // namespace

bool body_asleep(const mjModel* model, const mjData* data, int body) {
  return has_sleep_flags(model) && data->userdata[body] != 0.0;
}

void set_body_asleep(mjData* data, int body, bool asleep) { data->userdata[body] = asleep ? 1.0 : 0.0; }

int sleep_aware_contact_filter(const mjModel* model, mjData* data, int geom1, int geom2) {
  const int body1 = model->geom_bodyid[geom1], body2 = model->geom_bodyid[geom2];
  const bool asleep1 = body_asleep(model, data, body1), asleep2 = body_asleep(model, data, body2);
  const int contype1 = asleep1 ? contact_bit_sleeper : model->geom_contype[geom1];
  const int contype2 = asleep2 ? contact_bit_sleeper : model->geom_contype[geom2];
  const int conaffinity1 = asleep1 ? 0 : model->geom_conaffinity[geom1];
  const int conaffinity2 = asleep2 ? 0 : model->geom_conaffinity[geom2];
  if ((contype1 & conaffinity2) == 0 && (contype2 & conaffinity1) == 0) return 1;

  const int weld1 = model->body_weldid[body1], weld2 = model->body_weldid[body2];
  if (weld1 == weld2) return 1;
  const int weld_parent1 = model->body_weldid[model->body_parentid[weld1]];
  const int weld_parent2 = model->body_weldid[model->body_parentid[weld2]];
  const bool filter_parent = (model->opt.disableflags & mjDSBL_FILTERPARENT) == 0 && weld1 != 0 && weld2 != 0;
  return filter_parent && (weld1 == weld_parent2 || weld2 == weld_parent1) ? 1 : 0;
}

}  // namespace pickahead::sim
