#include "scene.h"

#include <app/task_registry.h>
#include <fe/effect_registry.h>

#include <deal.II/base/exceptions.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace granbath
{
  using dealii::ParameterHandler;
  using dealii::Patterns::Bool;
  using dealii::Patterns::Double;
  using dealii::Patterns::Integer;
  using dealii::Patterns::List;
  using dealii::Patterns::Selection;

  namespace
  {
    constexpr double close_packing_2d = 0.9068996821171089; // pi/(2 sqrt 3)

    std::array<double, 2>
    parse_vector(const ParameterHandler &prm, const std::string &name)
    {
      const auto parts = dealii::Utilities::split_string_list(prm.get(name), ',');
      std::array<double, 2> v{{0.0, 0.0}};
      AssertThrow(parts.size() == 2,
                  dealii::ExcMessage("parameter '" + name + "' = '" + prm.get(name) +
                                     "' must have two components, e.g. '0.1, 0'"));
      for (unsigned int i = 0; i < 2; ++i)
        v[i] = dealii::Utilities::string_to_double(parts[i]);
      return v;
    }

    /// deal.II mangles entry names in JSON output (' ' -> %20 and so on).
    std::string
    demangle(const std::string &s)
    {
      std::string out;
      for (std::size_t i = 0; i < s.size(); ++i)
        if (s[i] == '%' && i + 2 < s.size())
        {
          out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
          i += 2;
        }
        else
          out += s[i];
      return out;
    }

    /// All entries below \p node whose value differs from the default, as
    /// "Path/To/Entry = value".
    void
    collect_non_defaults(const nlohmann::json     &node,
                         const std::string        &path,
                         std::vector<std::string> &out)
    {
      for (auto it = node.begin(); it != node.end(); ++it)
      {
        if (!it->is_object())
          continue;
        const std::string name = demangle(it.key());
        if (it->contains("value") && it->contains("default_value"))
        {
          if ((*it)["value"] != (*it)["default_value"])
            out.push_back(path + name + " = " + (*it)["value"].get<std::string>());
        }
        else
          collect_non_defaults(*it, path + name + "/", out);
      }
    }

    nlohmann::json
    as_json(const ParameterHandler &prm)
    {
      std::ostringstream s;
      prm.print_parameters(s, ParameterHandler::JSON);
      return nlohmann::json::parse(s.str());
    }

    void
    warn_if_set_in(const nlohmann::json           &tree,
                   const std::vector<std::string> &path,
                   const std::string              &reason,
                   std::vector<std::string>       &warnings)
    {
      const nlohmann::json *node = &tree;
      std::string           prefix;
      for (const auto &p : path)
      {
        // find the mangled key whose demangled name is p
        const nlohmann::json *next = nullptr;
        for (auto it = node->begin(); it != node->end(); ++it)
          if (demangle(it.key()) == p)
            next = &(*it);
        if (next == nullptr)
          return;
        node = next;
        prefix += p + "/";
      }
      std::vector<std::string> set;
      if (node->contains("value") && node->contains("default_value"))
      {
        // The path names a single entry, not a subsection.
        if ((*node)["value"] != (*node)["default_value"])
          set.push_back(prefix.substr(0, prefix.size() - 1) + " = " +
                        (*node)["value"].get<std::string>());
      }
      else
        collect_non_defaults(*node, prefix, set);
      for (const auto &s : set)
        warnings.push_back("parameter " + s + " is ignored: " + reason);
    }
  } // namespace

  namespace
  {
    // Each subsection is declared and parsed by a pair of functions next to
    // each other, one pair per settings struct.

    void
    declare_physics(ParameterHandler &prm)
    {
      prm.enter_subsection("Physics");
      {
        prm.declare_entry("Dimension",
                          "2",
                          Integer(2, 2),
                          "Velocity-space dimension d (only 2 is implemented).");
        prm.declare_entry("Gas particle mass",
                          "1",
                          Double(0),
                          "m, mass of a gas grain (mass units; the paper uses m = 1).");
        prm.declare_entry("Gas particle radius",
                          "0.01",
                          Double(0),
                          "r, radius of a gas grain (length units).");
        prm.declare_entry("Intruder mass",
                          "100",
                          Double(0),
                          "M, mass of the intruder (same units as m); eps^2 = m/M.");
        prm.declare_entry("Intruder radius",
                          "0.01",
                          Double(0),
                          "R, radius of the intruder (length units).");
        prm.declare_entry("Restitution coefficient",
                          "0.8",
                          Double(0, 1),
                          "alpha in [0,1]: normal restitution of every collision.");
        prm.declare_entry("Packing fraction",
                          "0.00785",
                          Double(0, 1),
                          "phi, area fraction of the gas, below 2D close packing "
                          "pi/(2 sqrt 3) = 0.9069; n = phi/(pi r^2).");
        prm.declare_entry("Bath temperature",
                          "1",
                          Double(0),
                          "T_b, temperature of the thermal bath (energy units).");
        prm.declare_entry("Bath drag",
                          "0.1",
                          Double(0),
                          "gamma_b, drag coefficient of the bath on every grain "
                          "(mass per time).");
        prm.declare_entry("Gas mean velocity",
                          "0, 0",
                          List(Double(), 2, 2, ","),
                          "u = (u_x, u_y), mean velocity of the Gaussian gas "
                          "(velocity units; the paper's appendix). Both gas models "
                          "honour it.");
      }
      prm.leave_subsection();
    }

    kernels::PhysicalParameters
    parse_physics(ParameterHandler &prm)
    {
      kernels::PhysicalParameters p;
      prm.enter_subsection("Physics");
      p.dimension         = prm.get_integer("Dimension");
      p.gas_mass          = prm.get_double("Gas particle mass");
      p.gas_radius        = prm.get_double("Gas particle radius");
      p.intruder_mass     = prm.get_double("Intruder mass");
      p.intruder_radius   = prm.get_double("Intruder radius");
      p.restitution       = prm.get_double("Restitution coefficient");
      p.packing_fraction  = prm.get_double("Packing fraction");
      p.bath_temperature  = prm.get_double("Bath temperature");
      p.bath_drag         = prm.get_double("Bath drag");
      p.gas_mean_velocity = parse_vector(prm, "Gas mean velocity");
      prm.leave_subsection();
      return p;
    }

    void
    declare_effects(ParameterHandler &prm)
    {
      prm.enter_subsection("Effects");
      {
        prm.declare_entry("Bath",
                          "true",
                          Bool(),
                          "Whether the thermal bath acts on the intruder. The gas is "
                          "always driven by the bath (that sets T_g).");
        prm.declare_entry("Gas model",
                          "langevin",
                          Selection(gas_model_selection()),
                          gas_model_documentation());
        prm.declare_entry("Enskog correction",
                          "true",
                          Bool(),
                          "true: g2 = (1 - 7 phi/16)/(1 - phi)^2 in chi and chi_g; "
                          "false: g2 = 1.");
        for (const auto &e : effect_registry())
          if (!e.subsection.empty())
          {
            prm.enter_subsection(e.subsection);
            e.declare_parameters(prm);
            prm.leave_subsection();
          }
      }
      prm.leave_subsection();
    }

    /// Effects/Bath, Gas model and Enskog correction into \p s.
    void
    parse_effects(ParameterHandler &prm, Scene &s)
    {
      prm.enter_subsection("Effects");
      s.bath                      = prm.get_bool("Bath");
      s.gas_model                 = prm.get("Gas model");
      s.physics.enskog_correction = prm.get_bool("Enskog correction");
      prm.leave_subsection();
    }

    void
    declare_initial_condition(ParameterHandler &prm)
    {
      prm.enter_subsection("Initial condition");
      {
        prm.declare_entry("Type",
                          "gaussian",
                          Selection("gaussian|function"),
                          "'gaussian': isotropic Gaussian of the given temperature and "
                          "mean; 'function': the expression below (normalised to 1).");
        prm.declare_entry("Temperature",
                          "2",
                          Double(0),
                          "Temperature of the initial Gaussian, M <|V - mean|^2>/d "
                          "(energy units).");
        prm.declare_entry("Mean velocity",
                          "0, 0",
                          List(Double(), 2, 2, ","),
                          "Mean of the initial Gaussian (velocity units).");
        prm.declare_entry("Function expression",
                          "exp(-(vx^2+vy^2))",
                          dealii::Patterns::Anything(),
                          "muparser expression of vx, vy (physical velocity units), "
                          "non-negative; normalised to unit mass on the mesh.");
        prm.declare_entry("Function constants",
                          "",
                          dealii::Patterns::Anything(),
                          "Constants for the expression, e.g. 'a=1, b=2'.");
      }
      prm.leave_subsection();
    }

    InitialConditionSettings
    parse_initial_condition(ParameterHandler &prm)
    {
      InitialConditionSettings ic;
      prm.enter_subsection("Initial condition");
      ic.type        = prm.get("Type");
      ic.temperature = prm.get_double("Temperature");
      ic.mean        = parse_vector(prm, "Mean velocity");
      ic.expression  = prm.get("Function expression");
      ic.constants   = prm.get("Function constants");
      prm.leave_subsection();
      return ic;
    }

    void
    declare_mesh(ParameterHandler &prm)
    {
      prm.enter_subsection("Mesh");
      {
        prm.declare_entry("Domain half width",
                          "0",
                          Double(0),
                          "Half width of the square velocity domain, in reference "
                          "thermal speeds sqrt(T_ref/M) (T_ref: Langevin T_tr of the "
                          "active sources). 0 = automatic: covers 'Number of thermal "
                          "speeds' around both the stationary state and the initial "
                          "condition.");
        prm.declare_entry("Number of thermal speeds",
                          "8",
                          Double(1),
                          "Automatic sizing: half width in thermal speeds of the "
                          "stationary and initial distributions.");
        prm.declare_entry("Cells per thermal speed",
                          "1",
                          Double(0.01),
                          "Resolution of the mesh core, in cells per thermal speed: "
                          "the reference one, or that of a colder initial Gaussian.");
        prm.declare_entry(
            "Core half width",
            "0",
            Double(0),
            "Half width of the uniform core around the stationary mean, in "
            "reference thermal speeds; 0 = automatic (see 'Core thermal "
            "speeds').");
        prm.declare_entry(
            "Core thermal speeds",
            "5",
            Double(0),
            "Automatic core: covers this many thermal speeds of the "
            "stationary and initial distributions; cells grow by 'Grading' "
            "outside it. A value >= 'Number of thermal speeds' gives a "
            "uniform mesh.");
        prm.declare_entry("Grading",
                          "1.3",
                          Double(1, 3),
                          "Growth ratio of successive cell widths outside the core.");
      }
      prm.leave_subsection();
    }

    MeshSettings
    parse_mesh(ParameterHandler &prm)
    {
      MeshSettings m;
      prm.enter_subsection("Mesh");
      m.half_width              = prm.get_double("Domain half width");
      m.n_sigmas                = prm.get_double("Number of thermal speeds");
      m.cells_per_thermal_speed = prm.get_double("Cells per thermal speed");
      m.core_half_width         = prm.get_double("Core half width");
      m.core_sigmas             = prm.get_double("Core thermal speeds");
      m.grading                 = prm.get_double("Grading");
      prm.leave_subsection();
      return m;
    }

    void
    declare_discretization(ParameterHandler &prm)
    {
      prm.enter_subsection("Discretization");
      {
        prm.declare_entry("Element degree",
                          "4",
                          Integer(1, 6),
                          "Polynomial degree p of the continuous Q_p elements.");
        prm.declare_entry(
            "Unknown",
            "auto",
            Selection("auto|density|gaussian-ratio"),
            "What the FE field is: 'density' = P; 'gaussian-ratio' = "
            "h = P/G with G the Langevin Gaussian of the scene (exact "
            "discrete equilibrium for Ornstein-Uhlenbeck operators); "
            "'auto' = gaussian-ratio for bath/langevin, density otherwise.");
      }
      prm.leave_subsection();
    }

    /// Discretization/Element degree and Unknown into \p s.
    void
    parse_discretization(ParameterHandler &prm, Scene &s)
    {
      prm.enter_subsection("Discretization");
      s.degree       = prm.get_integer("Element degree");
      s.unknown_name = prm.get("Unknown");
      prm.leave_subsection();
    }

    void
    declare_time_stepping(ParameterHandler &prm)
    {
      prm.enter_subsection("Time stepping");
      {
        prm.declare_entry(
            "End time",
            "10",
            Double(0),
            "Final time in relaxation times M/Gamma of the reference theory.");
        prm.declare_entry(
            "Output interval",
            "0.5",
            Double(0),
            "Diagnostics cadence, in relaxation times; 0 = only the end.");
        prm.declare_entry("Method",
                          "implicit",
                          Selection("implicit|explicit"),
                          "ARKODE method: 'implicit' = DIRK with the mass matrix and "
                          "preconditioned GMRES stage solves (stiff-safe); "
                          "'explicit' = ERK (cheap for coarse meshes only).");
        prm.declare_entry("Order",
                          "5",
                          Integer(2, 8),
                          "Order of the ARKODE method (implicit: 2-5, explicit: 2-8).");
        prm.declare_entry("Relative tolerance",
                          "1e-7",
                          Double(0),
                          "ARKODE relative local error tolerance.");
        prm.declare_entry("Absolute tolerance",
                          "1e-12",
                          Double(0),
                          "ARKODE absolute local error tolerance on the scaled density "
                          "P' = P v_s^2 (whose peak is about 1/(2 pi)).");
        prm.declare_entry(
            "Preconditioner",
            "auto",
            Selection("auto|ilu|direct|near-field"),
            "Preconditioner of the GMRES stage solves: ILU(0) or a sparse "
            "direct (UMFPACK) factorisation of M - gamma K, or (near-field) "
            "the direct factorisation of its entries on the mesh's neighbour "
            "pattern only. 'auto': ILU for the Ornstein-Uhlenbeck models "
            "(2.5x faster there), near-field for a jump kernel (boltzmann: "
            "its pattern reaches every cell within the kernel's reach), "
            "direct otherwise (ILU stalls on the tail-sized Kramers-Moyal "
            "meshes).");
      }
      prm.leave_subsection();
    }

    TimeSteppingSettings
    parse_time_stepping(ParameterHandler &prm)
    {
      TimeSteppingSettings t;
      prm.enter_subsection("Time stepping");
      t.end_time           = prm.get_double("End time");
      t.output_interval    = prm.get_double("Output interval");
      t.method             = prm.get("Method");
      t.order              = prm.get_integer("Order");
      t.relative_tolerance = prm.get_double("Relative tolerance");
      t.absolute_tolerance = prm.get_double("Absolute tolerance");
      t.preconditioner     = prm.get("Preconditioner");
      prm.leave_subsection();
      return t;
    }

    void
    declare_output(ParameterHandler &prm)
    {
      prm.enter_subsection("Output");
      {
        prm.declare_entry("Directory",
                          "output",
                          dealii::Patterns::Anything(),
                          "Where results go (created; must be writable). The command "
                          "line's --output overrides it.");
        prm.declare_entry("Snapshots",
                          "false",
                          Bool(),
                          "Write a VTU snapshot of P at every output time.");
        prm.declare_entry(
            "Progress",
            "true",
            Bool(),
            "Show a progress line on stderr for runs longer than a moment.");
      }
      prm.leave_subsection();
    }

    OutputSettings
    parse_output(ParameterHandler &prm)
    {
      OutputSettings o;
      prm.enter_subsection("Output");
      o.directory = prm.get("Directory");
      o.snapshots = prm.get_bool("Snapshots");
      o.progress  = prm.get_bool("Progress");
      prm.leave_subsection();
      return o;
    }

    /// The checks across parameters (the patterns have checked single values).
    void
    check_scene(const Scene &s)
    {
      using dealii::ExcMessage;
      const auto &p = s.physics;
      AssertThrow(p.gas_mass > 0 && p.intruder_mass > 0,
                  ExcMessage("Physics/Gas particle mass and Physics/Intruder mass must "
                             "be positive (got m = " +
                             std::to_string(p.gas_mass) +
                             ", M = " + std::to_string(p.intruder_mass) + ")."));
      AssertThrow(p.gas_radius > 0 && p.intruder_radius > 0,
                  ExcMessage("Physics/Gas particle radius and Physics/Intruder radius "
                             "must be positive."));
      AssertThrow(p.packing_fraction > 0 && p.packing_fraction < close_packing_2d,
                  ExcMessage("Physics/Packing fraction = " +
                             std::to_string(p.packing_fraction) +
                             " must lie in (0, 0.9069), below 2D close packing."));
      AssertThrow(p.bath_drag > 0 && p.bath_temperature > 0,
                  ExcMessage("Physics/Bath drag and Physics/Bath temperature must be "
                             "positive: the bath drives the gas and sets T_g."));
      AssertThrow(
          s.bath || s.gas_model != "none",
          ExcMessage("No effect is active: Effects/Bath = false and Effects/Gas "
                     "model = none leave nothing to simulate. Turn on at least "
                     "one."));
      AssertThrow(s.initial.temperature > 0 || s.initial.type != "gaussian",
                  ExcMessage("Initial condition/Temperature must be positive."));
      if (s.time.method == "implicit")
        AssertThrow(
            s.time.order >= 2 && s.time.order <= 5,
            ExcMessage("Time stepping/Order = " + std::to_string(s.time.order) +
                       ": ARKODE's implicit (DIRK) methods have orders 2 to 5."));
      AssertThrow(s.time.relative_tolerance > 0 && s.time.absolute_tolerance > 0,
                  ExcMessage("Time stepping/Relative tolerance and Absolute tolerance "
                             "must be positive."));
      AssertThrow(!s.output.directory.empty(),
                  ExcMessage("Output/Directory must not be empty."));
    }

    /// Warnings for the parameters of inactive effects.
    void
    warn_inactive_effects(Scene &s)
    {
      for (const auto &e : effect_registry())
        if (!e.subsection.empty())
        {
          const bool active =
              (e.slot == EffectSlot::bath) ? s.bath : (s.gas_model == e.name);
          if (!active)
            warn_if_set(
                s, {"Effects", e.subsection}, "effect '" + e.name + "' is not active");
        }
    }

    /// Warnings for the own subsections of the tasks that do not run.
    void
    warn_inactive_tasks(Scene &s)
    {
      for (const auto &t : task_registry())
        if (!t.subsection.empty() && t.name != s.task)
          warn_if_set(s, {t.subsection}, "Task = " + s.task + ", not " + t.name);
    }
  } // namespace

  void
  warn_if_set(Scene                          &scene,
              const std::vector<std::string> &path,
              const std::string              &reason)
  {
    warn_if_set_in(as_json(*scene.parameters), path, reason, scene.warnings);
  }

  void
  declare_scene_parameters(ParameterHandler &prm)
  {
    prm.declare_entry(
        "Task", "evolve", Selection(task_selection()), task_documentation());
    declare_physics(prm);
    declare_effects(prm);
    declare_initial_condition(prm);
    declare_mesh(prm);
    declare_discretization(prm);
    declare_time_stepping(prm);
    declare_output(prm);
    for (const auto &t : task_registry())
      if (t.declare_parameters)
        t.declare_parameters(prm);
  }

  Scene
  parse_scene(ParameterHandler &prm)
  {
    Scene s;
    s.parameters = &prm;
    s.task       = prm.get("Task");
    s.physics    = parse_physics(prm);
    parse_effects(prm, s);
    s.initial = parse_initial_condition(prm);
    s.mesh    = parse_mesh(prm);
    parse_discretization(prm, s);
    s.time   = parse_time_stepping(prm);
    s.output = parse_output(prm);
    check_scene(s);
    warn_inactive_effects(s);
    warn_inactive_tasks(s);
    const TaskEntry &task           = find_task(s.task);
    s.starts_from_initial_condition = task.starts_from_initial_condition;
    task.validate(s);
    return s;
  }

  void
  read_scene_file(ParameterHandler &prm, const std::string &file)
  {
    AssertThrow(std::filesystem::exists(file),
                dealii::ExcMessage("scene file '" + file + "' does not exist."));
    std::ifstream in(file);
    AssertThrow(in.good(),
                dealii::ExcMessage("scene file '" + file + "' cannot be read."));
    // deal.II resolves 'include' relative to the working directory; a scene's
    // includes are meant relative to the scene file, so resolve them here (line
    // by line, so deal.II's line numbers stay right).
    const auto         base = std::filesystem::path(file).parent_path();
    std::ostringstream resolved;
    for (std::string line; std::getline(in, line);)
    {
      const auto first = line.find_first_not_of(" \t");
      if (first != std::string::npos && (line.compare(first, 8, "include ") == 0 ||
                                         line.compare(first, 8, "INCLUDE ") == 0))
      {
        std::string target = line.substr(first + 8);
        target.erase(0, target.find_first_not_of(" \t"));
        target.erase(target.find_last_not_of(" \t\r") + 1);
        const auto candidate = base / target;
        if (std::filesystem::path(target).is_relative() &&
            std::filesystem::exists(candidate))
          line = "include " + candidate.string();
      }
      resolved << line << '\n';
    }
    std::istringstream text(resolved.str());
    prm.parse_input(text, file);
  }

  Scene
  read_scene(ParameterHandler &prm, const std::string &file)
  {
    read_scene_file(prm, file);
    Scene s = parse_scene(prm);
    s.file  = file;
    return s;
  }

  std::vector<std::string>
  parameter_paths(const ParameterHandler &prm)
  {
    std::vector<std::string>                                               paths;
    const std::function<void(const nlohmann::json &, const std::string &)> walk =
        [&](const nlohmann::json &node, const std::string &prefix)
    {
      for (auto it = node.begin(); it != node.end(); ++it)
        if (it->is_object())
        {
          const std::string name = prefix + demangle(it.key());
          if (it->contains("value") && it->contains("default_value"))
            paths.push_back(name);
          else
            walk(*it, name + "/");
        }
    };
    walk(as_json(prm), "");
    std::sort(paths.begin(), paths.end());
    return paths;
  }

  void
  set_parameter(ParameterHandler  &prm,
                const std::string &path,
                const std::string &value)
  {
    const auto parts = dealii::Utilities::split_string_list(path, '/');
    AssertThrow(!parts.empty(), dealii::ExcMessage("empty parameter path"));
    for (std::size_t i = 0; i + 1 < parts.size(); ++i)
      prm.enter_subsection(parts[i]);
    bool matches = true;
    try
    {
      prm.set(parts.back(), value);
    }
    catch (const ParameterHandler::ExcValueDoesNotMatchPattern &)
    {
      matches = false;
    }
    catch (...)
    {
      for (std::size_t i = 0; i + 1 < parts.size(); ++i)
        prm.leave_subsection();
      throw;
    }
    for (std::size_t i = 0; i + 1 < parts.size(); ++i)
      prm.leave_subsection();
    if (matches)
      return;
    // The pattern's description, e.g. [Double 0...1 (inclusive)].
    const auto            tree = as_json(prm);
    const nlohmann::json *node = &tree;
    for (const auto &p : parts)
      for (auto it = node->begin(); it != node->end(); ++it)
        if (demangle(it.key()) == p)
        {
          node = &(*it);
          break;
        }
    const std::string pattern = node->contains("pattern_description")
                                    ? (*node)["pattern_description"].get<std::string>()
                                    : std::string("of the entry");
    AssertThrow(false,
                dealii::ExcMessage("'" + value + "' is not a valid value of " + path +
                                   " (pattern " + pattern + ")"));
  }

} // namespace granbath
