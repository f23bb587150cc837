// Task = sweep: the scene's base task (Sweep/Base task) at every point of one
// or two swept scene entries (their outer product). Every point is the scene
// file read again by the scene parser with the swept values set, so it is
// exactly the single run of the scene with those values written in; it runs
// with its full outputs in OUT/point_NNN_<entry>=<value>/. One row per point
// goes to sweep.csv and sweep.json (the values, every scalar of the point's
// summary.json, status, error), a plot to sweep.png (scripts/plot_sweep.py).
// A failed point is recorded and the sweep goes on; a point whose outputs are
// complete (summary.json, written last, next to the same effective
// parameters) is not recomputed, so an interrupted sweep resumes. docs/sweeps.md.

#include <app/output.h>
#include <app/parallel.h>
#include <app/tasks/tasks.h>
#include <kernels/stopwatch.h>
#include <kernels/text.h>

#include <deal.II/base/exceptions.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>

namespace granbath::tasks
{
  namespace
  {
    namespace fs = std::filesystem;
    using dealii::ExcMessage;

    /// The entries of subsection Sweep (declared and reset from this table).
    struct SweepEntry
    {
      const char *name;
      const char *default_value;
      const char *documentation;
    };

    const std::vector<SweepEntry> &
    sweep_entries()
    {
      static const std::vector<SweepEntry> entries = {
          {"Base task",
           "stationary",
           "The task run at every point: any registered task but sweep."},
          {"Parameter",
           "",
           "The swept scene entry as its path, e.g. 'Physics/Packing fraction' "
           "(granbath --print-parameters shows the paths)."},
          {"Values",
           "",
           "The values of Parameter, a comma list ('2, 5, 25'); values that "
           "contain commas (Physics/Gas mean velocity) are separated by ';'. "
           "Each must match the entry's pattern. Give Values or Range."},
          {"Range",
           "",
           "The values of Parameter as a range: 'linear FIRST LAST N' (N evenly "
           "spaced values, both ends included) or 'log FIRST LAST N' (evenly "
           "spaced in log, FIRST and LAST > 0); N >= 2, values rounded to 12 "
           "significant digits. Give Values or Range."},
          {"Parameter 2",
           "",
           "Optional second swept entry: the points are the outer product, "
           "Parameter the outer loop."},
          {"Values 2", "", "The values of Parameter 2 (as Values)."},
          {"Range 2", "", "The values of Parameter 2 as a range (as Range)."},
          {"Plot quantities",
           "T_tr",
           "summary.json keys plotted against Parameter in sweep.png (nested "
           "keys joined by '.', e.g. theory.D_tr), one panel each; keys joined "
           "by '&' share a panel (monte_carlo.D_tr & "
           "comparison.D_tr.boltzmann.value); empty = no plot."},
          {"Theory curve",
           "",
           "The Langevin theory (summary.json's theory block, from the kernels) "
           "at many values of Parameter, written to sweep_theory.csv and drawn "
           "as the curve of sweep.png: 'auto' (201 values over the entry's "
           "valid range when its pattern bounds it on both sides, e.g. [0, 1] "
           "for Physics/Restitution coefficient, else over the swept values, "
           "in log if Range is log), 'linear FIRST LAST N' or 'log FIRST LAST "
           "N'; empty = none (the theory of the points alone)."},
      };
      return entries;
    }

    struct SweptParameter
    {
      std::string              path;
      std::vector<std::string> values; ///< exactly the text set in the scene
      std::string              scale;  ///< list | linear | log
    };

    struct SweepSettings
    {
      std::string                 base_task;
      std::vector<SweptParameter> parameters;      ///< one or two
      std::vector<std::string>    plot_quantities; ///< panels: keys joined by '&'
      /// Sweep/Theory curve: the values of Parameter the theory is evaluated
      /// at (path empty: no curve).
      SweptParameter theory;
    };

    struct Point
    {
      unsigned int             index = 0;
      std::vector<std::string> values; ///< one per swept parameter
      std::string              directory;
    };

    std::string
    join(const std::vector<std::string> &items, const std::string &separator)
    {
      std::string out;
      for (const auto &i : items)
        out += (out.empty() ? "" : separator) + i;
      return out;
    }

    /// \p text as a number if all of it is one (and finite).
    std::optional<double>
    as_number(const std::string &text)
    {
      const std::string t = trim(text);
      if (t.empty())
        return std::nullopt;
      char        *end = nullptr;
      const double x   = std::strtod(t.c_str(), &end);
      if (end != t.c_str() + t.size() || !std::isfinite(x))
        return std::nullopt;
      return x;
    }

    /// The swept path must name a scene entry the sweep may set.
    void
    check_path(const dealii::ParameterHandler &prm,
               const std::string              &path,
               const std::string              &entry)
    {
      const auto paths = parameter_paths(prm);
      if (std::find(paths.begin(), paths.end(), path) != paths.end())
      {
        AssertThrow(path != "Task",
                    ExcMessage("Sweep/" + entry +
                               " = Task: the task of every point is Sweep/Base "
                               "task; sweep a parameter of the scene instead."));
        AssertThrow(
            path.rfind("Sweep/", 0) != 0,
            ExcMessage("Sweep/" + entry + " = " + path +
                       ": a sweep cannot sweep its own settings; name a "
                       "parameter of the scene, e.g. 'Physics/Intruder mass'."));
        AssertThrow(path != "Output/Directory",
                    ExcMessage("Sweep/" + entry +
                               " = Output/Directory: the sweep puts every point in "
                               "its own subdirectory of the output directory; "
                               "sweep a parameter of the scene instead."));
        return;
      }
      // Not an entry: say which names exist where the path went wrong.
      std::vector<std::string> settable;
      for (const auto &p : paths)
        if (p != "Task" && p.rfind("Sweep/", 0) != 0)
          settable.push_back(p);
      const std::string closest = closest_match(
          settable, path, std::max<std::size_t>(3, path.size() / 4), true);
      // From the path itself (a subsection?) up to the top level.
      std::string              prefix = path + "/";
      std::vector<std::string> names;
      const auto               slash = [](const std::string &s) { return s.find('/'); };
      while (true)
      {
        const auto cut         = prefix.rfind('/');
        prefix                 = cut == std::string::npos ? "" : prefix.substr(0, cut);
        const std::string head = prefix.empty() ? "" : prefix + "/";
        for (const auto &p : paths)
          if (p.rfind(head, 0) == 0)
          {
            const std::string rest = p.substr(head.size());
            const std::string name = rest.substr(0, slash(rest));
            if (names.empty() || names.back() != name)
              names.push_back(name);
          }
        if (!names.empty() || prefix.empty())
          break;
      }
      std::string message = "Sweep/" + entry + " = '" + path +
                            "' names no scene entry" +
                            (prefix == path ? " (it is a subsection)" : "");
      if (!closest.empty())
        message += "; did you mean '" + closest + "'?";
      message += (prefix.empty() ? std::string(" The top level has: ")
                                 : " Subsection " + prefix + " has: ") +
                 join(names, ", ") +
                 ". Write the path as SUBSECTION/ENTRY (granbath --print-parameters).";
      AssertThrow(false, ExcMessage(message));
    }

    /// The summary keys of one Sweep/Plot quantities panel ('a & b').
    std::vector<std::string>
    panel_keys(const std::string &panel)
    {
      std::vector<std::string> keys;
      for (const auto &k : dealii::Utilities::split_string_list(panel, '&'))
        if (!trim(k).empty())
          keys.push_back(trim(k));
      return keys;
    }

    /// The bounds A, B of a numeric pattern "[Double A...B ...]" or
    /// "[Integer A...B ...]"; nullopt for any other pattern.
    std::optional<std::pair<double, double>>
    pattern_bounds(const std::string &pattern)
    {
      for (const std::string kind : {"[Double ", "[Integer "})
        if (pattern.rfind(kind, 0) == 0)
        {
          // deal.II writes "[Double 0...1 (inclusive)]" and
          // "[Integer range 20...2147483647 (inclusive)]".
          std::string rest = pattern.substr(kind.size());
          if (rest.rfind("range ", 0) == 0)
            rest = rest.substr(6);
          const auto dots = rest.find("...");
          if (dots == std::string::npos)
            return std::nullopt;
          const std::string upper =
              rest.substr(dots + 3, rest.find(' ', dots) - dots - 3);
          const auto a = as_number(rest.substr(0, dots)), b = as_number(upper);
          // An open end is MAX_DOUBLE or the largest int.
          const double inf = std::numeric_limits<double>::infinity();
          const double open =
              kind == "[Integer " ? std::numeric_limits<int>::max() : 1e300;
          return std::make_pair(a && *a > -open ? *a : -inf, b && *b < open ? *b : inf);
        }
      return std::nullopt;
    }

    /// 'linear FIRST LAST N' or 'log FIRST LAST N'.
    SweptParameter
    parse_range(const std::string &text, const std::string &entry)
    {
      std::istringstream       in(text);
      std::vector<std::string> tokens;
      for (std::string t; in >> t;)
        tokens.push_back(t);
      const std::string fix =
          "; write 'linear FIRST LAST N' or 'log FIRST LAST N', e.g. 'log 1 1000 4'.";
      AssertThrow(
          tokens.size() == 4 && (tokens[0] == "linear" || tokens[0] == "log"),
          ExcMessage("Sweep/" + entry + " = '" + text + "' does not parse" + fix));
      const auto first = as_number(tokens[1]), last = as_number(tokens[2]);
      const auto n = as_number(tokens[3]);
      AssertThrow(first && last && n,
                  ExcMessage("Sweep/" + entry + " = '" + text +
                             "': FIRST, LAST and N must be numbers" + fix));
      AssertThrow(*n >= 2 && *n <= 100000 && std::floor(*n) == *n,
                  ExcMessage("Sweep/" + entry + " = '" + text +
                             "': N must be a whole number of points >= 2" + fix));
      const bool log = tokens[0] == "log";
      AssertThrow(!log || (*first > 0 && *last > 0),
                  ExcMessage("Sweep/" + entry + " = '" + text +
                             "': a log range needs FIRST > 0 and LAST > 0; use "
                             "'linear' for ranges through zero."));
      SweptParameter p;
      p.scale                = tokens[0];
      const unsigned int n_x = static_cast<unsigned int>(*n);
      for (unsigned int i = 0; i < n_x; ++i)
      {
        const double f = static_cast<double>(i) / (n_x - 1);
        double       x =
            log ? std::exp(std::log(*first) + f * (std::log(*last) - std::log(*first)))
                      : *first + f * (*last - *first);
        if (i == 0)
          x = *first;
        if (i == n_x - 1)
          x = *last;
        std::ostringstream s;
        s << std::setprecision(12) << x;
        p.values.push_back(s.str());
      }
      return p;
    }

    /// A comma list (';' when a value itself holds commas).
    SweptParameter
    parse_list(const std::string &text, const std::string &entry)
    {
      const char     separator = text.find(';') != std::string::npos ? ';' : ',';
      SweptParameter p;
      p.scale = "list";
      std::string        item;
      std::istringstream in(text);
      while (std::getline(in, item, separator))
      {
        AssertThrow(!trim(item).empty(),
                    ExcMessage("Sweep/" + entry + " = '" + text +
                               "' has an empty item; write a comma list such as "
                               "'2, 5, 25'."));
        p.values.push_back(trim(item));
      }
      AssertThrow(text.back() != separator,
                  ExcMessage("Sweep/" + entry + " = '" + text +
                             "' ends with a separator; write a comma list such as "
                             "'2, 5, 25'."));
      return p;
    }

    /// Sweep/Theory curve: the values of \p swept's entry the theory is
    /// evaluated at, each checked against the entry's pattern (path empty:
    /// no curve).
    SweptParameter
    theory_values(const std::string        &text,
                  dealii::ParameterHandler &scratch,
                  const SweptParameter     &swept)
    {
      SweptParameter curve;
      if (text.empty())
        return curve;
      const std::string entry = "Theory curve";
      if (text == "auto")
      {
        const auto bounds = pattern_bounds(parameter_pattern(scratch, swept.path));
        std::vector<double> values;
        for (const auto &v : swept.values)
          if (const auto x = as_number(v))
            values.push_back(*x);
        AssertThrow(bounds && values.size() == swept.values.size(),
                    ExcMessage("Sweep/Theory curve = auto: " + swept.path +
                               " is not a numeric entry; sweep a number, or leave "
                               "Sweep/Theory curve empty."));
        const bool finite =
            std::isfinite(bounds->first) && std::isfinite(bounds->second);
        const double lo =
            finite ? bounds->first : *std::min_element(values.begin(), values.end());
        const double hi =
            finite ? bounds->second : *std::max_element(values.begin(), values.end());
        AssertThrow(hi > lo,
                    ExcMessage("Sweep/Theory curve = auto: the swept values of " +
                               swept.path +
                               " span no range; give 'linear FIRST LAST N' or 'log "
                               "FIRST LAST N'."));
        const bool         log = !finite && swept.scale == "log";
        std::ostringstream range;
        range << std::setprecision(17) << (log ? "log " : "linear ") << lo << ' ' << hi
              << " 201";
        curve = parse_range(range.str(), entry);
      }
      else
        curve = parse_range(text, entry);
      curve.path = swept.path;
      for (const auto &v : curve.values)
      {
        try
        {
          set_parameter(scratch, swept.path, v);
        }
        catch (const std::exception &e)
        {
          AssertThrow(false,
                      ExcMessage("Sweep/Theory curve = '" + text +
                                 "': " + user_message(e) + "; give a range that " +
                                 swept.path + " accepts."));
        }
      }
      return curve;
    }

    std::string
    get(dealii::ParameterHandler &prm, const std::string &name)
    {
      prm.enter_subsection("Sweep");
      const std::string value = trim(prm.get(name));
      prm.leave_subsection();
      return value;
    }

    /// Subsection Sweep, checked; throws a user-facing message naming the entry.
    SweepSettings
    read_sweep(dealii::ParameterHandler &prm)
    {
      SweepSettings s;
      s.base_task = get(prm, "Base task");
      std::vector<std::string> tasks;
      for (const auto &t : task_registry())
        if (t.name != "sweep")
          tasks.push_back(t.name);
      AssertThrow(s.base_task != "sweep",
                  ExcMessage("Sweep/Base task = sweep: a sweep runs another task at "
                             "every point; choose one of " +
                             join(tasks, ", ") + "."));
      AssertThrow(std::find(tasks.begin(), tasks.end(), s.base_task) != tasks.end(),
                  ExcMessage("Sweep/Base task = '" + s.base_task +
                             "' is not a task; choose one of " + join(tasks, ", ") +
                             "."));

      // A scratch handler checks every value against its entry's pattern.
      dealii::ParameterHandler scratch;
      declare_scene_parameters(scratch);
      for (const std::string suffix : {"", " 2"})
      {
        const std::string path   = get(prm, "Parameter" + suffix);
        const std::string values = get(prm, "Values" + suffix);
        const std::string range  = get(prm, "Range" + suffix);
        if (path.empty())
        {
          AssertThrow(!suffix.empty(),
                      ExcMessage("Sweep/Parameter is empty: name the scene entry to "
                                 "sweep, e.g. 'Physics/Intruder mass' (granbath "
                                 "--print-parameters lists them)."));
          AssertThrow(values.empty() && range.empty(),
                      ExcMessage("Sweep/" +
                                 std::string(values.empty() ? "Range 2" : "Values 2") +
                                 " is set but Sweep/Parameter 2 is empty: name the "
                                 "second swept entry or remove the values."));
          continue;
        }
        check_path(prm, path, "Parameter" + suffix);
        AssertThrow(s.parameters.empty() || s.parameters[0].path != path,
                    ExcMessage("Sweep/Parameter 2 = Sweep/Parameter = " + path +
                               ": sweep two different entries (or one, with all "
                               "its values in Sweep/Values)."));
        AssertThrow(values.empty() != range.empty(),
                    ExcMessage(values.empty()
                                   ? "Sweep/Parameter" + suffix + " = " + path +
                                         " has no values: set Sweep/Values" + suffix +
                                         " (a comma list) or Sweep/Range" + suffix +
                                         " (linear|log FIRST LAST N)."
                                   : "Sweep/Values" + suffix + " and Sweep/Range" +
                                         suffix +
                                         " are both set: give the values one way."));
        const std::string entry = (values.empty() ? "Range" : "Values") + suffix;
        SweptParameter    p =
            values.empty() ? parse_range(range, entry) : parse_list(values, entry);
        p.path = path;
        for (const auto &v : p.values)
        {
          try
          {
            set_parameter(scratch, path, v);
          }
          catch (const std::exception &e)
          {
            AssertThrow(false,
                        ExcMessage("Sweep/" + entry + ": " + user_message(e) +
                                   "; give values that " + path + " accepts."));
          }
        }
        s.parameters.push_back(p);
      }
      for (const auto &q :
           dealii::Utilities::split_string_list(get(prm, "Plot quantities"), ','))
        if (!trim(q).empty())
        {
          AssertThrow(!panel_keys(q).empty(),
                      ExcMessage("Sweep/Plot quantities: '" + trim(q) +
                                 "' names no key; join summary keys by '&' to "
                                 "share a panel, e.g. 'monte_carlo.D_tr & "
                                 "comparison.D_tr.boltzmann.value'."));
          s.plot_quantities.push_back(trim(q));
        }
      s.theory = theory_values(get(prm, "Theory curve"), scratch, s.parameters[0]);
      return s;
    }

    /// "point_007_Intruder_mass=25": index, then each entry's name and value
    /// with everything but [A-Za-z0-9.+-] turned into '_'.
    std::string
    directory_name(const SweepSettings            &sweep,
                   const unsigned int              index,
                   const unsigned int              n_points,
                   const std::vector<std::string> &values)
    {
      const auto clean = [](std::string s)
      {
        for (char &c : s)
          if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '+' &&
              c != '-')
            c = '_';
        return s;
      };
      const int          width = std::max<int>(3, std::to_string(n_points - 1).size());
      std::ostringstream name;
      name << "point_" << std::setw(width) << std::setfill('0') << index;
      for (std::size_t k = 0; k < values.size(); ++k)
      {
        const std::string &path = sweep.parameters[k].path;
        name << '_' << clean(path.substr(path.rfind('/') + 1)) << '='
             << clean(values[k]);
      }
      return name.str();
    }

    std::vector<Point>
    make_points(const SweepSettings &sweep)
    {
      const auto &first    = sweep.parameters[0].values;
      const auto  second   = sweep.parameters.size() > 1 ? sweep.parameters[1].values
                                                         : std::vector<std::string>{""};
      const unsigned int n = first.size() * second.size();
      std::vector<Point> points;
      for (const auto &a : first)
        for (const auto &b : second)
        {
          Point p;
          p.index = points.size();
          p.values.push_back(a);
          if (sweep.parameters.size() > 1)
            p.values.push_back(b);
          p.directory = directory_name(sweep, p.index, n, p.values);
          points.push_back(p);
        }
      return points;
    }

    /// The scalars of a summary, nested keys joined by '.'; short numeric
    /// arrays (mean velocities) as key.0, key.1.
    void
    flatten(const nlohmann::json &node, const std::string &prefix, nlohmann::json &out)
    {
      for (auto it = node.begin(); it != node.end(); ++it)
      {
        const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
        if (it->is_object())
          flatten(*it, key, out);
        else if (it->is_array())
        {
          const bool numbers = it->size() <= 4 &&
                               std::all_of(it->begin(),
                                           it->end(),
                                           [](const auto &x) { return x.is_number(); });
          if (numbers)
            for (std::size_t i = 0; i < it->size(); ++i)
              out[key + "." + std::to_string(i)] = (*it)[i];
        }
        else
          out[key] = *it;
      }
    }

    /// The point's summary.json if its outputs are complete: summary.json
    /// (written last) parses, belongs to \p task, and the parameters.prm
    /// next to it is \p parameters (the point's effective parameters now).
    std::optional<nlohmann::json>
    complete_summary(const fs::path    &directory,
                     const std::string &parameters,
                     const std::string &task)
    {
      std::ifstream prm(directory / "parameters.prm", std::ios::binary);
      std::ifstream summary(directory / "summary.json");
      if (!prm || !summary)
        return std::nullopt;
      std::ostringstream text;
      text << prm.rdbuf();
      if (text.str() != parameters)
        return std::nullopt;
      try
      {
        nlohmann::json j = nlohmann::json::parse(summary);
        // An interrupted point wrote a summary flagged incomplete.
        if (j.is_object() && j.value("task", "") == task && j.value("complete", true))
          return j;
      }
      catch (const nlohmann::json::exception &)
      {
      }
      return std::nullopt;
    }

    struct Row
    {
      std::string    status; ///< ok | failed
      std::string    error;
      nlohmann::json values  = nlohmann::json::object(); ///< flattened summary
      bool           resumed = false;
    };

    /// The point's scene: the scene file parsed again, with Task = the base
    /// task, subsections Sweep and Expectations at their defaults and the
    /// swept values set.
    void
    point_parameters(dealii::ParameterHandler &prm,
                     const Scene              &scene,
                     const SweepSettings      &sweep,
                     const Point              &point)
    {
      // The scene as it was read and set (a file or the Python module's
      // object): its handler, its includes resolved.
      declare_scene_parameters(prm);
      std::ostringstream text;
      scene.parameters->print_parameters(text, dealii::ParameterHandler::ShortPRM);
      prm.parse_input_from_string(text.str());
      prm.set("Task", sweep.base_task);
      prm.enter_subsection("Sweep");
      for (const auto &e : sweep_entries())
        prm.set(e.name, e.default_value);
      prm.leave_subsection();
      // The sweep's expectations are the sweep's (granbath --check): a point
      // checks nothing, and --record rewriting them must not make the
      // complete points look stale.
      prm.enter_subsection("Expectations");
      prm.set("Checks", "");
      prm.set("Recorded by", "");
      prm.leave_subsection();
      for (std::size_t k = 0; k < point.values.size(); ++k)
        set_parameter(prm, sweep.parameters[k].path, point.values[k]);
    }

    std::string
    csv_field(const nlohmann::json &v)
    {
      std::string s;
      if (v.is_null())
        return "";
      s = v.is_string() ? v.get<std::string>() : v.dump();
      if (s.find_first_of(",\"\n\r") == std::string::npos)
        return s;
      std::string quoted = "\"";
      for (const char c : s)
        quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
      return quoted + "\"";
    }

    /// The Langevin theory (summary.json's theory block, from the kernels)
    /// of the scene at every value of Sweep/Theory curve, times the values
    /// of Parameter 2: each value goes through the scene parser as a point
    /// would, so the curve is the theory.* of the points wherever they meet.
    /// Values the scene's cross-checks reject are left out (n_skipped).
    struct TheoryCurve
    {
      std::string  csv;
      unsigned int n_rows = 0, n_skipped = 0;
    };

    TheoryCurve
    theory_curve(const Scene &scene, const SweepSettings &sweep)
    {
      TheoryCurve curve;
      const bool  two = sweep.parameters.size() > 1;
      const auto  second =
          two ? sweep.parameters[1].values : std::vector<std::string>{""};
      std::vector<nlohmann::json>           rows;
      std::vector<std::vector<std::string>> values;
      // The scene is read once; each value is then set as a point's would
      // be (setting an entry again replaces it, as a later `set` line does).
      dealii::ParameterHandler prm;
      Point                    first;
      first.values = {sweep.theory.values.front()};
      if (two)
        first.values.push_back(second.front());
      point_parameters(prm, scene, sweep, first);
      for (const auto &a : sweep.theory.values)
        for (const auto &b : second)
        {
          try
          {
            set_parameter(prm, sweep.parameters[0].path, a);
            if (two)
              set_parameter(prm, sweep.parameters[1].path, b);
            nlohmann::json flat = nlohmann::json::object();
            flatten(theory_summary(parse_scene(prm)), "theory", flat);
            rows.push_back(flat);
            values.push_back(two ? std::vector<std::string>{a, b}
                                 : std::vector<std::string>{a});
          }
          catch (const std::exception &)
          {
            ++curve.n_skipped;
          }
        }
      std::vector<std::string> keys;
      for (const auto &r : rows)
        for (auto it = r.begin(); it != r.end(); ++it)
          keys.push_back(it.key());
      std::sort(keys.begin(), keys.end());
      keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
      std::ostringstream csv;
      csv << csv_field(sweep.parameters[0].path);
      if (two)
        csv << ',' << csv_field(sweep.parameters[1].path);
      for (const auto &k : keys)
        csv << ',' << csv_field(k);
      csv << '\n';
      for (std::size_t i = 0; i < rows.size(); ++i)
      {
        for (std::size_t k = 0; k < values[i].size(); ++k)
          csv << (k ? "," : "") << csv_field(values[i][k]);
        for (const auto &k : keys)
          csv << ',' << (rows[i].contains(k) ? csv_field(rows[i][k]) : std::string());
        csv << '\n';
      }
      curve.csv    = csv.str();
      curve.n_rows = rows.size();
      return curve;
    }

    /// A point's summary from its directory: the complete one a former run
    /// left (\p resumed), else the one of its run now, continued from its
    /// checkpoint if it has one of the same parameters.
    nlohmann::json
    point_summary_on_disk(dealii::ParameterHandler &prm,
                          const Scene              &scene,
                          const SweepSettings      &sweep,
                          const Point              &point,
                          const RunRecord          &record,
                          const RunOptions         &options,
                          RunCapture               *capture,
                          bool                     &resumed)
    {
      const fs::path     directory = record.path(point.directory);
      std::ostringstream text;
      prm.print_parameters(text, dealii::ParameterHandler::ShortPRM);
      auto summary = complete_summary(directory, text.str(), sweep.base_task);
      resumed      = summary.has_value();
      if (summary)
        return *summary;
      // An interrupted point with a checkpoint of the same parameters
      // continues from it; anything else is recomputed (a stale summary.json
      // must not mark a half-rewritten point complete).
      bool resume = false;
      try
      {
        resume = read_checkpoint(directory.string())["parameters"] == text.str();
      }
      catch (const std::exception &)
      {
      }
      if (!resume)
        fs::remove_all(directory);
      Scene point_scene = parse_scene(prm);
      point_scene.file  = scene.file;
      for (const auto &w : point_scene.warnings)
        std::cerr << "granbath: warning: " << point.directory << ": " << w << "\n";
      RunOptions point_options       = options;
      point_options.output_directory = directory.string();
      point_options.resume           = resume;
      point_options.capture          = capture;
      // A point is one rank's (the sweep shares out the points).
      point_options.distributed = false;
      point_options.writer      = true;
      point_options.quiet       = options.quiet || !options.writer;
      run_scene(point_scene, point_options);
      summary = complete_summary(directory, text.str(), sweep.base_task);
      AssertThrow(summary,
                  ExcMessage("the point's run finished without a complete "
                             "summary.json"));
      return *summary;
    }

    /// A point's summary from its run in memory (a sweep that writes no
    /// files: the Python module), its results in \p capture.
    nlohmann::json
    point_summary_in_memory(dealii::ParameterHandler &prm,
                            const Scene              &scene,
                            const Point              &point,
                            const RunOptions         &options,
                            RunCapture               &capture)
    {
      Scene point_scene = parse_scene(prm);
      point_scene.file  = scene.file;
      for (const auto &w : point_scene.warnings)
        std::cerr << "granbath: warning: " << point.directory << ": " << w << "\n";
      RunOptions point_options       = options;
      point_options.output_directory = "";
      point_options.capture          = &capture;
      point_options.distributed      = false;
      point_options.writer           = true;
      point_options.quiet            = options.quiet || !options.writer;
      return run_scene(point_scene, point_options);
    }

    Row
    run_point(const Scene         &scene,
              const SweepSettings &sweep,
              const Point         &point,
              const RunRecord     &record,
              const RunOptions    &options)
    {
      Row             row;
      const Stopwatch stopwatch;
      RunCapture      capture;
      capture.name = point.directory;
      try
      {
        dealii::ParameterHandler prm;
        point_parameters(prm, scene, sweep, point);
        nlohmann::json summary =
            !record.in_memory_only()
                ? point_summary_on_disk(prm,
                                        scene,
                                        sweep,
                                        point,
                                        record,
                                        options,
                                        options.capture ? &capture : nullptr,
                                        row.resumed)
                : point_summary_in_memory(prm, scene, point, options, capture);
        if (options.capture != nullptr)
        {
          if (capture.summary.is_null()) // complete before: its summary.json
            capture.summary = summary;
          options.capture->points.push_back(std::move(capture));
        }
        // The rows hold results: what computed a point is in its own
        // summary.json (and the sweep's summary says what ran the sweep).
        summary.erase("provenance");
        flatten(summary, "", row.values);
        row.status = "ok";
      }
      catch (const RunInterrupted &)
      {
        throw; // the sweep stops; a rerun resumes the point
      }
      catch (const std::exception &e)
      {
        row.status                = "failed";
        row.error                 = user_message(e);
        row.values["wall_time_s"] = stopwatch.seconds();
      }
      return row;
    }

    /// The rows as they go into sweep.csv and sweep.json: the point, its
    /// directory, the swept values, status, error, then every summary scalar.
    nlohmann::json
    table(const SweepSettings      &sweep,
          const std::vector<Point> &points,
          const std::vector<Row>   &rows,
          std::vector<std::string> &columns)
    {
      columns = {"point", "directory"};
      for (const auto &p : sweep.parameters)
        columns.push_back(p.path);
      columns.push_back("status");
      columns.push_back("error");
      std::vector<std::string> keys;
      for (const auto &r : rows)
        for (auto it = r.values.begin(); it != r.values.end(); ++it)
          keys.push_back(it.key());
      std::sort(keys.begin(), keys.end());
      keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
      columns.insert(columns.end(), keys.begin(), keys.end());

      nlohmann::json out = nlohmann::json::array();
      for (std::size_t i = 0; i < rows.size(); ++i)
      {
        nlohmann::json j = nlohmann::json::object();
        j["point"]       = points[i].index;
        j["directory"]   = points[i].directory;
        for (std::size_t k = 0; k < sweep.parameters.size(); ++k)
        {
          const auto x = as_number(points[i].values[k]);
          j[sweep.parameters[k].path] =
              x ? nlohmann::json(*x) : nlohmann::json(points[i].values[k]);
        }
        j["status"] = rows[i].status;
        j["error"]  = rows[i].error;
        for (const auto &k : keys)
          j[k] = rows[i].values.contains(k) ? rows[i].values[k] : nlohmann::json();
        out.push_back(j);
      }
      return out;
    }

    /// sweep.csv and sweep.json with the rows so far (rewritten after every
    /// point, atomically, so that a long sweep can be watched).
    void
    write_tables(const RunRecord          &record,
                 const Scene              &scene,
                 const SweepSettings      &sweep,
                 const std::vector<Point> &points,
                 const std::vector<Row>   &rows,
                 const nlohmann::json     &theory)
    {
      std::vector<std::string> columns;
      const nlohmann::json     points_json = table(sweep, points, rows, columns);

      std::ostringstream csv;
      for (std::size_t c = 0; c < columns.size(); ++c)
        csv << (c ? "," : "") << csv_field(columns[c]);
      csv << '\n';
      for (std::size_t i = 0; i < rows.size(); ++i)
      {
        for (std::size_t c = 0; c < columns.size(); ++c)
        {
          const bool swept = c >= 2 && c < 2 + sweep.parameters.size();
          // The swept values exactly as set in the scene.
          csv << (c ? "," : "")
              << (swept ? csv_field(points[i].values[c - 2])
                        : csv_field(points_json[i][columns[c]]));
        }
        csv << '\n';
      }
      record.write_now("sweep.csv", csv.str());

      nlohmann::json parameters = nlohmann::json::array();
      for (const auto &p : sweep.parameters)
        parameters.push_back(
            {{"path", p.path}, {"values", p.values}, {"scale", p.scale}});
      const auto n_failed = std::count_if(
          rows.begin(), rows.end(), [](const Row &r) { return r.status != "ok"; });
      nlohmann::json j = {{"scene", scene.file},
                          {"base_task", sweep.base_task},
                          {"parameters", parameters},
                          {"plot_quantities", sweep.plot_quantities},
                          {"theory_curve", theory},
                          {"n_points", points.size()},
                          {"n_done", rows.size()},
                          {"n_failed", n_failed},
                          {"columns", columns},
                          {"points", points_json}};
      record.write_now("sweep.json", j.dump(2) + "\n");
    }

    /// The banner: the number of points, the base task and the swept values.
    void
    announce(const RunRecord          &record,
             const SweepSettings      &sweep,
             const std::vector<Point> &points)
    {
      std::string over;
      for (const auto &p : sweep.parameters)
      {
        const bool commas = std::any_of(p.values.begin(),
                                        p.values.end(),
                                        [](const std::string &v)
                                        { return v.find(',') != std::string::npos; });
        over += (over.empty() ? " over " : " x ") + p.path + " = " +
                join(p.values, commas ? "; " : ", ");
      }
      record.banner(": " + std::to_string(points.size()) +
                    " points of Task = " + sweep.base_task + over);
    }

    /// Sweep/Theory curve into sweep_theory.csv; its description for
    /// sweep.json and summary.json (null without a curve).
    nlohmann::json
    write_theory_curve(RunRecord           &record,
                       const Scene         &scene,
                       const SweepSettings &sweep,
                       const RunOptions    &options)
    {
      nlohmann::json theory;
      if (sweep.theory.path.empty() || !options.writer)
        return theory;
      const TheoryCurve curve = theory_curve(scene, sweep);
      record.write_now("sweep_theory.csv", curve.csv);
      theory = {{"file", "sweep_theory.csv"},
                {"path", sweep.theory.path},
                {"first", sweep.theory.values.front()},
                {"last", sweep.theory.values.back()},
                {"scale", sweep.theory.scale},
                {"n_values", sweep.theory.values.size()},
                {"n_rows", curve.n_rows},
                {"n_skipped", curve.n_skipped}};
      if (curve.n_skipped > 0)
        record.warn("Sweep/Theory curve: " + std::to_string(curve.n_skipped) +
                    " values of " + sweep.theory.path +
                    " are rejected by the scene's checks and left out of "
                    "sweep_theory.csv");
      return theory;
    }

    /// The points' outcomes so far, for the closing lines and summary.json.
    struct Tally
    {
      unsigned int n_failed = 0, n_resumed = 0;
      std::string  first_failure;
    };

    /// One line per finished point: on stdout if it is ok, on stderr (the
    /// writer's) if it failed.
    void
    report_point(const RunRecord     &record,
                 const RunOptions    &options,
                 const SweepSettings &sweep,
                 const std::size_t    n_points,
                 const Point         &point,
                 const Row           &row,
                 Tally               &tally)
    {
      std::string what;
      for (std::size_t k = 0; k < point.values.size(); ++k)
        what += (k ? ", " : "") + sweep.parameters[k].path + " = " + point.values[k];
      std::ostringstream line;
      line << "granbath: sweep point " << point.index + 1 << "/" << n_points << " ("
           << what << "): ";
      if (row.status == "ok")
      {
        tally.n_resumed += row.resumed;
        line << (row.resumed ? "complete, not recomputed" : "ok");
        for (const auto &panel : sweep.plot_quantities)
          for (const auto &q : panel_keys(panel))
            if (row.values.contains(q))
              line << ", " << q << " = " << row.values[q].dump();
        line << "; " << point.directory;
        if (record.talk())
          std::cout << line.str() << "\n" << std::flush;
      }
      else
      {
        ++tally.n_failed;
        if (tally.first_failure.empty())
          tally.first_failure = point.directory + ": " + row.error;
        if (options.writer)
          std::cerr << line.str() << "failed: " << row.error << "\n";
      }
    }

    /// Every rank's rows, in point order: rank r's k-th row is point r + k n.
    std::vector<Row>
    gather_rows(const std::vector<Row>   &mine,
                const std::vector<Point> &points,
                const unsigned int        n_parts)
    {
      nlohmann::json own = nlohmann::json::array();
      for (const auto &r : mine)
        own.push_back({{"status", r.status},
                       {"error", r.error},
                       {"values", r.values},
                       {"resumed", r.resumed}});
      std::vector<nlohmann::json> all;
      for (const auto &text : all_gather(own.dump()))
        all.push_back(nlohmann::json::parse(text));
      std::vector<Row> rows;
      for (const auto &point : points)
      {
        const auto &j = all[point.index % n_parts][point.index / n_parts];
        rows.push_back({j["status"], j["error"], j["values"], j["resumed"]});
      }
      return rows;
    }

    /// The points, each reported as it finishes and sweep.csv and sweep.json
    /// rewritten after it. A distributed sweep (app/parallel.h): rank r runs
    /// the points r, r + n, ...; the rows are then exchanged and rank 0
    /// writes them.
    std::vector<Row>
    run_points(const Scene              &scene,
               const SweepSettings      &sweep,
               const std::vector<Point> &points,
               const RunRecord          &record,
               const RunOptions         &options,
               const nlohmann::json     &theory,
               Tally                    &tally)
    {
      const unsigned int n_parts = options.distributed ? n_ranks() : 1,
                         part    = options.distributed ? rank() : 0;
      std::vector<Row> rows, mine;
      for (const auto &point : points)
      {
        if (point.index % n_parts != part)
          continue;
        try
        {
          mine.push_back(run_point(scene, sweep, point, record, options));
        }
        catch (const RunInterrupted &e)
        {
          throw RunInterrupted(
              "sweep interrupted by a signal in point " + point.directory +
                  " (its complete part and checkpoint are kept; the complete points "
                  "too); run the sweep's scene again to continue: complete points are "
                  "not recomputed and the interrupted one resumes",
              e.signal);
        }
        if (n_parts == 1)
        {
          rows.push_back(mine.back());
          report_point(
              record, options, sweep, points.size(), point, rows.back(), tally);
          write_tables(record, scene, sweep, points, rows, theory);
        }
      }
      if (n_parts > 1)
      {
        rows = gather_rows(mine, points, n_parts);
        for (const auto &point : points)
          report_point(
              record, options, sweep, points.size(), point, rows[point.index], tally);
        if (options.writer)
          write_tables(record, scene, sweep, points, rows, theory);
      }
      return rows;
    }

    /// sweep.png if a Sweep/Plot quantity is in the points' summaries (a
    /// warning for each that is not), else the plot skipped.
    void
    plot_sweep(RunRecord                      &record,
               const SweepSettings            &sweep,
               const std::vector<std::string> &columns)
    {
      std::vector<std::string> plotted;
      for (const auto &panel : sweep.plot_quantities)
        for (const auto &q : panel_keys(panel))
          if (std::find(columns.begin(), columns.end(), q) == columns.end())
            record.warn("Sweep/Plot quantities: '" + q +
                        "' is in no point's summary.json (e.g. T_tr, a2, theory.T_tr; "
                        "see the columns of sweep.csv)");
          else
            plotted.push_back(q);
      if (plotted.empty())
        record.skip_plot("no Sweep/Plot quantities");
      else
        record.plot("plot_sweep.py", {"sweep.json"}, "sweep.png");
    }

    nlohmann::json
    run(const Scene &scene, const RunOptions &options)
    {
      const SweepSettings sweep  = read_sweep(*scene.parameters);
      const auto          points = make_points(sweep);
      RunRecord           record(scene, options);
      // Complete points are what a rerun resumes from: keep them if the sweep
      // itself fails.
      record.keep_outputs_on_failure();
      // The physics and theory of a single run: every point has its own.
      record.summary().erase("physics");
      record.summary().erase("theory");
      announce(record, sweep, points);
      // Sweep/Theory curve: written first (it takes no solve), so that a
      // long sweep's plot can be drawn from its first point on.
      const nlohmann::json theory = write_theory_curve(record, scene, sweep, options);
      Tally                tally;
      const auto           rows =
          run_points(scene, sweep, points, record, options, theory, tally);

      std::vector<std::string> columns;
      // The rows go into summary.json too, so that granbath --check can
      // name a point's value (sweep/points/0/T_tr; docs/accuracy.md).
      const nlohmann::json point_rows = table(sweep, points, rows, columns);
      plot_sweep(record, sweep, columns);
      nlohmann::json parameters = nlohmann::json::array();
      for (const auto &p : sweep.parameters)
        parameters.push_back(
            {{"path", p.path}, {"values", p.values}, {"scale", p.scale}});
      const unsigned int n_parts = options.distributed ? n_ranks() : 1;
      record.summary()["sweep"]  = {{"base_task", sweep.base_task},
                                    {"parameters", parameters},
                                    {"n_points", points.size()},
                                    {"n_ok", points.size() - tally.n_failed},
                                    {"n_failed", tally.n_failed},
                                    {"n_not_recomputed", tally.n_resumed},
                                    {"mpi_ranks", n_parts},
                                    {"theory_curve", theory},
                                    {"points", point_rows}};
      const double wall          = record.elapsed_seconds();
      const auto   summary       = record.finish();
      if (tally.n_failed > 0)
        throw RunIncomplete(std::to_string(tally.n_failed) + " of " +
                            std::to_string(points.size()) +
                            " sweep points failed (first: " + tally.first_failure +
                            "); every row is in " + record.place("sweep.csv"));
      if (record.talk())
        std::cout << "granbath: sweep of " << points.size() << " points done ("
                  << tally.n_resumed << " complete before, not recomputed), "
                  << std::setprecision(3) << wall << " s; results in "
                  << record.place("sweep.csv") << "\n";
      return summary;
    }
  } // namespace

  namespace
  {
    /// The sweep's own summary (its points' results are below sweep/points/).
    std::vector<std::string>
    sweep_quantities()
    {
      return {"sweep/n_points",
              "sweep/n_ok",
              "sweep/n_failed",
              "sweep/n_not_recomputed",
              "sweep/mpi_ranks",
              "sweep/points/*/*",
              "sweep/points/*/*/*",
              "wall_time_s"};
    }
  } // namespace

  TaskEntry
  sweep()
  {
    TaskEntry t;
    t.name        = "sweep";
    t.description = "runs Sweep/Base task at every value of one or two swept scene "
                    "entries (subsection Sweep; docs/sweeps.md)";
    t.subsection  = "Sweep";
    t.declare_parameters = [](dealii::ParameterHandler &prm)
    {
      prm.enter_subsection("Sweep");
      for (const auto &e : sweep_entries())
        prm.declare_entry(
            e.name, e.default_value, dealii::Patterns::Anything(), e.documentation);
      prm.leave_subsection();
    };
    t.validate = [](Scene &s) { read_sweep(*s.parameters); };
    // Each point is checked as a scene of its own, in its own dimension.
    t.dimensions = {2, 3};
    t.parallel   = true;
    t.run        = run;
    t.quantities = sweep_quantities;
    return t;
  }
} // namespace granbath::tasks
