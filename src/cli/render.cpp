// pickahead render: the 16-bit depth image (and a colour picture) of a freshly dropped scene.

#include <cstdio>
#include <memory>

#include "command.hpp"
#include "options.hpp"
#include "pickahead/image/png_io.hpp"
#include "pickahead/sim/sim_robot.hpp"

namespace pickahead::cli {

namespace {

struct RenderOptions {
  SceneOptions scene;
  std::string out, color;
  bool sensor_model = false;
};

int render(const RenderOptions& o) {
  sim::SimRobot robot(o.scene.sim_config(o.sensor_model));
  const OrthographicImage image = robot.render_depth(0, o.sensor_model);
  write_depth_png(o.out, image);
  std::printf("wrote %s: %d x %d pixels, %.0f px/m, depth %.3f-%.3f m, %d objects in bin 0\n", o.out.c_str(),
              image.width(), image.height(), image.pixel_density(), image.depth_min_m(), image.depth_max_m(),
              robot.objects_in_bin(0));
  if (!o.color.empty()) {
    write_rgb_png(o.color, robot.take_color_image(0));
    std::printf("wrote %s\n", o.color.c_str());
  }
  return 0;
}

}  // namespace

void add_render_command(CLI::App& app, Commands& commands) {
  auto options = std::make_shared<RenderOptions>();
  auto* cmd = app.add_subcommand("render", "write the 16-bit depth image of bin 0 of a freshly dropped scene");
  options->scene.add_to(*cmd, "blocks", 40, /*sensor_flag=*/false);
  cmd->add_option("--out", options->out, "16-bit depth PNG to write")->required();
  cmd->add_option("--color", options->color, "also write a colour picture (8-bit RGB PNG)");
  cmd->add_flag("--sensor-model", options->sensor_model, "apply the stereo sensor model (noise, missing edges)");
  commands.push_back({cmd, [options](const Invocation&) { return render(*options); }});
}

}  // namespace pickahead::cli
