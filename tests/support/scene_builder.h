#pragma once
// Build a Scene in memory from .prm text, for solver unit tests.
#include <app/scene.h>

#include <deal.II/base/parameter_handler.h>

#include <memory>
#include <string>

namespace granbath::testing
{
  /// Owns the handler the scene points into.
  struct SceneFixture
  {
    std::unique_ptr<dealii::ParameterHandler> prm;
    Scene                                     scene;
  };

  inline SceneFixture
  make_scene(const std::string &prm_text)
  {
    SceneFixture f;
    f.prm = std::make_unique<dealii::ParameterHandler>();
    declare_scene_parameters(*f.prm);
    f.prm->parse_input_from_string(prm_text);
    f.scene = parse_scene(*f.prm);
    return f;
  }
} // namespace granbath::testing
