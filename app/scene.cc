#include "scene.h"

#include <app/prm_text.h>
#include <app/task_registry.h>
#include <kernels/text.h>
#include <solver/effect_registry.h>
#include <solver/fokker_planck.h>
#include <solver/physics_parameters.h>

#include <deal.II/base/exceptions.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

namespace granbath
{
  using dealii::ParameterHandler;
  using dealii::Patterns::Selection;

  namespace
  {
    /// Refuse an entry set twice in one file: deal.II's ParameterHandler
    /// silently keeps the last value. \p stack is the subsection path at the
    /// point of inclusion (an include is read inside the current
    /// subsection). A value set in an included file and again in the
    /// including one is a deliberate override and allowed.
    ///
    /// An include that closes a cycle (a file including itself, directly
    /// or through others) is refused here, naming the cycle: deal.II would
    /// recurse until the stack overflows. \p chain: the files being read,
    /// outermost first.
    void
    check_duplicate_entries(const std::filesystem::path       &file,
                            const std::vector<std::string>    &stack,
                            const std::string                 &shown,
                            std::vector<std::filesystem::path> chain = {})
    {
      std::string content;
      if (!read_prm_text(file.string(), content))
        return; // deal.II reports a missing include itself
      chain.push_back(std::filesystem::weakly_canonical(file));
      std::map<std::string, unsigned int> first_line;
      for (const auto &statement : prm_statements(content, stack))
      {
        if (statement.unterminated)
          continue; // deal.II does not read it either
        const unsigned int start = statement.first_line;
        if (statement.kind == PrmStatement::Kind::set)
        {
          const std::string path =
              std::accumulate(statement.path.begin(),
                              statement.path.end(),
                              std::string(),
                              [](auto a, const auto &b) { return a + b + "/"; }) +
              statement.name;
          const auto [it, fresh] = first_line.emplace(path, start);
          AssertThrow(fresh,
                      dealii::ExcMessage(
                          path + " is set twice in " + shown + ", on lines " +
                          std::to_string(it->second) + " and " + std::to_string(start) +
                          " (deal.II would silently keep the last); remove one"));
        }
        else if (statement.kind == PrmStatement::Kind::include)
        {
          const std::string    &rest   = statement.name;
          std::filesystem::path target = rest;
          if (target.is_relative() &&
              std::filesystem::exists(file.parent_path() / target))
            target = file.parent_path() / target;
          const auto closes = std::find(
              chain.begin(), chain.end(), std::filesystem::weakly_canonical(target));
          if (closes != chain.end())
          {
            std::string cycle;
            for (auto f = closes; f != chain.end(); ++f)
              cycle += f->filename().string() + " -> ";
            AssertThrow(false,
                        dealii::ExcMessage(
                            shown + ", line " + std::to_string(start) + ": 'include " +
                            rest + "' closes an include cycle (" + cycle +
                            closes->filename().string() + "); remove that include"));
          }
          check_duplicate_entries(target, statement.path, target.string(), chain);
        }
      }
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

    /// Every Double entry, read or not by the task that runs, must be a
    /// number double precision holds: "1e-400" matches deal.II's Double
    /// pattern but cannot be converted (it underflows), and a subsection the
    /// task ignores would carry it unnoticed into the next task that reads it.
    void
    check_doubles(const nlohmann::json &node, const std::string &path)
    {
      for (auto it = node.begin(); it != node.end(); ++it)
      {
        if (!it->is_object())
          continue;
        const std::string name = demangle(it.key());
        if (it->contains("value") && it->contains("pattern_description"))
        {
          const auto pattern = (*it)["pattern_description"].get<std::string>();
          const auto value   = (*it)["value"].get<std::string>();
          if (pattern.rfind("[Double", 0) != 0)
            continue;
          try
          {
            dealii::Utilities::string_to_double(value);
          }
          catch (...)
          {
            AssertThrow(
                false,
                dealii::ExcMessage(path + name + " = " + value +
                                   " is not a number double precision can "
                                   "hold (too close to 0 or too large): write 0 "
                                   "or a value between 1e-300 and 1e300"));
          }
        }
        else
          check_doubles(*it, path + name + "/");
      }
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
    /// Numerically meaningless scenes (docs/stability.md, "Numerically
    /// meaningless scenes"): the solver works in scaled units, but it forms
    /// each effect's coefficients in physical units first, drag rates
    /// gamma/M and diffusion coefficients gamma T/M^2, and the diagnostics form
    /// (T_ref/M)^2 (fourth moments) and the relaxation time M/Gamma. Each is
    /// c M^p; when one leaves the normal doubles [DBL_MIN, DBL_MAX] the
    /// operator holds inf or 0 and the factorisation fails. Checked in
    /// log10 so that the check itself cannot overflow; the message gives the
    /// range of M that keeps every combination normal for the other values.
    void
    check_double_range(const Scene &s)
    {
      using dealii::ExcMessage;
      const auto  &p      = s.physics;
      const auto   theory = s.reference_theory();
      const double lo     = std::log10(std::numeric_limits<double>::min()),
                   hi     = std::log10(std::numeric_limits<double>::max());
      struct Combination
      {
        std::string what; // formula and why the code forms it
        double      c;    // the combination is c M^power
        int         power;
      };
      std::vector<Combination> all = {
          {"M^2 (the diffusion coefficients divide by it)", 1.0, 2},
          {"(T_ref/M)^2 = v_s^4 (fourth moments and a2 in physical units)",
           theory.T_tr * theory.T_tr,
           -2},
          {"the relaxation time M/Gamma", 1.0 / theory.Gamma, 1}};
      if (s.bath)
      {
        all.push_back({"the bath's drag rate gamma_b/M", p.bath_drag, -1});
        all.push_back({"the bath's diffusion coefficient gamma_b T_b/M^2",
                       p.bath_drag * p.bath_temperature,
                       -2});
      }
      if (s.gas_model != "none")
      {
        all.push_back({"the gas's drag rate gamma_g/M", theory.gamma_g, -1});
        all.push_back({"the gas's diffusion coefficient gamma_g T_g'/M^2",
                       theory.gamma_g * theory.T_g_prime,
                       -2});
      }
      // The range of log10 M that keeps every combination normal.
      double min_log_m = -HUGE_VAL, max_log_m = HUGE_VAL;
      for (const auto &k : all)
      {
        if (!(std::isfinite(k.c) && k.c > 0))
        {
          std::ostringstream m;
          m << std::setprecision(3)
            << "the scene's coefficients overflow or underflow double precision: "
            << k.what << " has the factor " << k.c
            << " (from Physics/Bath temperature, Bath drag, Packing fraction, "
               "the masses and radii); use values of moderate size";
          AssertThrow(false, ExcMessage(m.str()));
        }
        const double a = (lo - std::log10(k.c)) / k.power,
                     b = (hi - std::log10(k.c)) / k.power;
        min_log_m      = std::max(min_log_m, std::min(a, b));
        max_log_m      = std::min(max_log_m, std::max(a, b));
      }
      const double log_m = std::log10(p.intruder_mass);
      for (const auto &k : all)
      {
        const double value = std::log10(k.c) + k.power * log_m;
        if (value >= lo && value <= hi)
          continue;
        std::ostringstream m;
        m << std::setprecision(3) << "Physics/Intruder mass = " << p.intruder_mass
          << ": " << k.what << " = 1e" << std::lround(value)
          << (value > hi ? " overflows" : " underflows")
          << " double precision (normal doubles lie in 2.2e-308..1.8e308), so the "
             "operator would hold inf or 0; ";
        if (min_log_m <= max_log_m)
          m << "use M between " << std::pow(10.0, min_log_m) << " and "
            << std::pow(10.0, max_log_m) << " for the scene's other values";
        else
          m << "no M keeps every coefficient finite for the scene's other "
               "values: bring Physics/Bath temperature and Bath drag to moderate "
               "sizes";
        AssertThrow(false, ExcMessage(m.str()));
      }
    }

    /// The task runs in the scene's dimension, or a line saying which do.
    void
    check_task_dimension(const TaskEntry &task, const unsigned int dimension)
    {
      const auto &d = task.dimensions;
      if (std::find(d.begin(), d.end(), dimension) != d.end())
        return;
      std::string runs_3d;
      for (const auto &t : task_registry())
        if (std::find(t.dimensions.begin(), t.dimensions.end(), 3u) !=
            t.dimensions.end())
          runs_3d += (runs_3d.empty() ? "Task = " : ", Task = ") + t.name;
      AssertThrow(
          false,
          dealii::ExcMessage("Physics/Dimension = " + std::to_string(dimension) +
                             ": Task = " + task.name +
                             " runs in d = 2 only so far; set Dimension = 2, or "
                             "use " +
                             runs_3d + "."));
    }

    /// The gas model exists in the scene's dimension, or a line saying
    /// which do (the registry's create_3d, solver/effect_registry.h).
    void
    check_effect_dimension(const Scene &s)
    {
      const unsigned int d = s.physics.dimension;
      for (const auto &name : s.active_effects())
      {
        const EffectEntry &entry = find_effect(name);
        if (entry.runs_in(d))
          continue;
        std::string models;
        for (const auto &e : effect_registry())
          if (e.slot == EffectSlot::gas_model && e.runs_in(d))
            models += (models.empty() ? "" : ", ") + e.name;
        AssertThrow(
            false,
            dealii::ExcMessage(
                "Effects/Gas model = " + name + " has no d = " + std::to_string(d) +
                " form yet; with Physics/Dimension = " + std::to_string(d) +
                " choose one of " + models + " (or none), or set Dimension = 2."));
      }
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
      const bool   disks = p.dimension == 2;
      const double limit = kernels::packing_limit(p.dimension);
      AssertThrow(p.packing_fraction > 0 && p.packing_fraction < limit,
                  ExcMessage("Physics/Packing fraction = " +
                             std::to_string(p.packing_fraction) + " must lie in (0, " +
                             (disks ? "0.9069), below 2D close packing."
                                    : "0.64), below 3D random close packing.")));
      AssertThrow(p.bath_drag > 0 && p.bath_temperature > 0,
                  ExcMessage("Physics/Bath drag and Physics/Bath temperature must be "
                             "positive: the bath drives the gas and sets T_g."));
      AssertThrow(
          s.bath || s.gas_model != "none",
          ExcMessage("No effect is active: Effects/Bath = false and Effects/Gas "
                     "model = none leave nothing to simulate. Turn on at least "
                     "one."));
      AssertThrow(s.initial.temperature > 0 ||
                      s.initial.type != InitialConditionSettings::Type::gaussian,
                  ExcMessage("Initial condition/Temperature must be positive."));
      if (s.time.method == TimeSteppingSettings::Method::implicit)
        AssertThrow(
            s.time.order >= 2 && s.time.order <= 5,
            ExcMessage("Time stepping/Order = " + std::to_string(s.time.order) +
                       ": ARKODE's implicit (DIRK) methods have orders 2 to 5."));
      AssertThrow(s.time.relative_tolerance > 0 && s.time.absolute_tolerance > 0,
                  ExcMessage("Time stepping/Relative tolerance and Absolute tolerance "
                             "must be positive."));
      // ARKODE refuses a relative tolerance below about 100 unit roundoffs
      // ("too much accuracy requested") and, inside deal.II's wrapper, retries
      // without end; refuse it here.
      {
        const double       min_rtol = 100 * std::numeric_limits<double>::epsilon();
        std::ostringstream m;
        m << std::setprecision(3)
          << "Time stepping/Relative tolerance = " << s.time.relative_tolerance
          << " asks ARKODE for more accuracy than "
          << "double precision holds (the smallest it accepts is about 100 unit "
             "roundoffs, "
          << min_rtol << "); use 1e-13 or more";
        AssertThrow(s.time.relative_tolerance >= min_rtol, ExcMessage(m.str()));
      }
      AssertThrow(!s.output.directory.empty(),
                  ExcMessage("Output/Directory must not be empty."));
      check_double_range(s);
    }

    /// Warnings for the parameters of inactive effects.
    void
    warn_inactive_effects(Scene &s)
    {
      for (const auto &e : effect_registry())
        if (!e.subsection.empty())
        {
          const bool every =
              find_task(s.task).runs_every_gas_model && e.role == EffectRole::physics;
          const bool active =
              (e.slot == EffectSlot::bath) ? s.bath : (s.gas_model == e.name || every);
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
    declare_physics_parameters(prm);
    declare_effect_parameters(prm);
    InitialConditionSettings::declare_parameters(prm);
    MeshSettings::declare_parameters(prm);
    DiscretizationSettings::declare_parameters(prm);
    TimeSteppingSettings::declare_parameters(prm);
    OutputSettings::declare_parameters(prm);
    declare_expectation_parameters(prm);
    ResourceSettings::declare_parameters(prm);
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
    s.physics    = parse_physics_parameters(prm);
    parse_effect_parameters(prm, s);
    s.initial.parse_parameters(prm);
    s.mesh.parse_parameters(prm);
    s.DiscretizationSettings::parse_parameters(prm);
    s.time.parse_parameters(prm);
    s.output.parse_parameters(prm);
    s.ResourceSettings::parse_parameters(prm);
    check_doubles(as_json(prm), "");
    check_task_dimension(find_task(s.task), s.physics.dimension);
    if (find_task(s.task).builds_effects)
      check_effect_dimension(s);
    check_scene(s);
    warn_inactive_effects(s);
    warn_inactive_tasks(s);
    const TaskEntry &task           = find_task(s.task);
    s.starts_from_initial_condition = task.starts_from_initial_condition;
    // A syntax error in the initial function is bad input: report it before
    // the run creates its output directory.
    if (s.starts_from_initial_condition)
      check_velocity_components(
          "Initial condition/Mean velocity",
          {s.initial.mean.begin(), s.initial.mean.begin() + s.initial.mean_components},
          s.physics.dimension);
    if (s.starts_from_initial_condition &&
        s.initial.type == InitialConditionSettings::Type::function)
    {
      if (s.physics.dimension == 2)
        parse_initial_function<2>(s.initial);
      else
        parse_initial_function<3>(s.initial);
    }
    if (s.mesh.accept_truncated_domain && s.mesh.half_width == 0)
      s.warnings.push_back("parameter Mesh/Accept truncated domain = true is "
                           "ignored: Mesh/Domain half width = 0 (automatic) "
                           "is sized by the code");
    task.validate(s);
    return s;
  }

  void
  read_scene_file(ParameterHandler &prm, const std::string &file)
  {
    AssertThrow(std::filesystem::exists(file),
                dealii::ExcMessage("scene file '" + file + "' does not exist."));
    std::string content;
    AssertThrow(read_prm_text(file, content),
                dealii::ExcMessage("scene file '" + file + "' cannot be read."));
    // deal.II resolves 'include' relative to the working directory; a scene's
    // includes are meant relative to the scene file, so resolve them here (an
    // include line replaced by another, so deal.II's line numbers stay right).
    std::vector<std::string> lines;
    {
      std::istringstream in(content);
      for (std::string line; std::getline(in, line);)
        lines.push_back(line);
    }
    const auto base = std::filesystem::path(file).parent_path();
    for (const auto &statement : prm_statements(content))
      if (statement.kind == PrmStatement::Kind::include && !statement.unterminated &&
          statement.first_line == statement.last_line)
      {
        const auto candidate = base / statement.name;
        if (std::filesystem::path(statement.name).is_relative() &&
            std::filesystem::exists(candidate))
          lines[statement.first_line - 1] = "include " + candidate.string();
        else
          AssertThrow(
              std::filesystem::exists(statement.name),
              dealii::ExcMessage("line " + std::to_string(statement.first_line) +
                                 ": include " + statement.name +
                                 " names no file (looked for " + candidate.string() +
                                 "); give its path relative to the scene file."));
      }
    std::ostringstream resolved;
    for (const auto &line : lines)
      resolved << line << '\n';
    check_duplicate_entries(file, {}, file);
    std::istringstream text(resolved.str());
    prm.parse_input(text, file);
  }

  Scene
  read_scene(ParameterHandler &prm, const std::string &file)
  {
    read_scene_file(prm, file);
    Scene s        = parse_scene(prm);
    s.file         = file;
    s.expectations = parse_expectations(prm, s.task);
    s.recorded_by  = parse_recorded_by(prm);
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
    std::string pattern = parameter_pattern(prm, path);
    if (pattern.empty())
      pattern = "of the entry";
    AssertThrow(false,
                dealii::ExcMessage("'" + value + "' is not a valid value of " + path +
                                   " (pattern " + pattern + ")"));
  }

  std::string
  parameter_pattern(const ParameterHandler &prm, const std::string &path)
  {
    // The pattern's description, e.g. [Double 0...1 (inclusive)].
    const auto            tree = as_json(prm);
    const nlohmann::json *node = &tree;
    for (const auto &p : dealii::Utilities::split_string_list(path, '/'))
    {
      const nlohmann::json *child = nullptr;
      for (auto it = node->begin(); it != node->end(); ++it)
        if (demangle(it.key()) == p)
        {
          child = &(*it);
          break;
        }
      if (!child)
        return "";
      node = child;
    }
    return node->contains("pattern_description")
               ? (*node)["pattern_description"].get<std::string>()
               : std::string();
  }
} // namespace granbath
