#include <chrono>
#include <cstdio>
#include "core/mesh_io.hpp"
#include "lhm/geometry.hpp"
#include "lhm/pipeline.hpp"
using namespace softdeca;
int main(){
  lhm::HeadModel m; lhm::TemplateOptions o;
  auto t0=std::chrono::steady_clock::now();
  lhm::build_template_geometry(m,o);
  double s=std::chrono::duration<double>(std::chrono::steady_clock::now()-t0).count();
  printf("time %.2f s skin V %d F %d skull V %d F %d muscles V %d F %d eyes %d\n", s, m.skin.num_vertices(), m.skin.num_faces(), m.skull.num_vertices(), m.skull.num_faces(), m.muscles.num_vertices(), m.muscles.num_faces(), m.eyes.num_vertices());
  write_obj("/tmp/probe/skin.obj", m.skin); write_obj("/tmp/probe/skull.obj", m.skull); write_obj("/tmp/probe/muscles.obj", m.muscles); write_obj("/tmp/probe/eyes.obj", m.eyes);
  for (auto& d : lhm::landmark_tissue_depths(m)) printf("%-16s normal %6.1f nearest %6.1f hit %d\n", d.name.c_str(), d.along_normal, d.nearest, d.ray_hit);
  printf("self-int skin %d skull %d\n", lhm::count_self_intersections(m.skin), lhm::count_self_intersections(m.skull));
}
