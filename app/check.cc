#include "check.h"

#include <app/monte_carlo_scene.h>
#include <app/output.h>
#include <app/prm_text.h>
#include <app/provenance.h>
#include <app/run.h>
#include <app/task_registry.h>
#include <kernels/text.h>

#include <deal.II/base/exceptions.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace granbath
{
  using dealii::ExcMessage;

  namespace
  {
    const std::string entry_path = "Expectations/Checks";

    /// Blanks of a scene line, its line ends included.
    std::string
    trim_line(const std::string &s)
    {
      return trim(s, " \t\r\n");
    }

    std::vector<std::string>
    split(const std::string &s, const char separator)
    {
      std::vector<std::string> parts;
      std::string              part;
      std::istringstream       in(s);
      while (std::getline(in, part, separator))
        parts.push_back(part);
      return parts;
    }

    /// \p text as a double if all of it (blanks aside) is one number.
    bool
    to_number(const std::string &text, double &x)
    {
      const std::string t = trim_line(text);
      if (t.empty())
        return false;
      char *end = nullptr;
      x         = std::strtod(t.c_str(), &end);
      return end == t.c_str() + t.size() && std::isfinite(x);
    }

    /// The pattern table of \p task (TaskEntry::quantities); false for a
    /// task without one (its quantities are then checked after the run only).
    bool
    task_quantities(const std::string &task, std::vector<std::string> &patterns)
    {
      for (const auto &entry : task_registry())
        if (entry.name == task && entry.quantities)
        {
          patterns = entry.quantities();
          // Every RunRecord writes the provenance block.
          for (const auto &q : provenance_quantities())
            patterns.push_back(q);
          return true;
        }
      return false;
    }

    bool
    matches(const std::string &pattern, const std::string &path)
    {
      const auto p = split(pattern, '/'), q = split(path, '/');
      if (p.size() != q.size())
        return false;
      for (std::size_t i = 0; i < p.size(); ++i)
        if (p[i] != "*" && p[i] != q[i])
          return false;
      return true;
    }

    /// The keys that may hold the error estimate of \p quantity, in the order
    /// they are tried: QUANTITY_error, QUANTITY_stderr; for a `value` key its
    /// siblings error, stderr; for an array element the same of the array, at
    /// the element's index.
    std::vector<std::vector<std::string>>
    estimate_keys(const std::string &quantity)
    {
      auto       path    = split(quantity, '/');
      const bool element = path.size() >= 2 && path.back().find_first_not_of(
                                                   "0123456789") == std::string::npos;
      const std::size_t name = element ? path.size() - 2 : path.size() - 1;
      const std::string base = path[name];
      // a sweep row's flattened compare key: comparison.T_tr.boltzmann.value
      const bool dotted =
          base.size() > 6 && base.compare(base.size() - 6, 6, ".value") == 0;
      const std::string stem = dotted ? base.substr(0, base.size() - 5) : "";
      const std::vector<std::string> names =
          base == "value" ? std::vector<std::string>{"error", "stderr"}
          : dotted        ? std::vector<std::string>{stem + "error", stem + "stderr"}
                          : std::vector<std::string>{base + "_error", base + "_stderr"};
      std::vector<std::vector<std::string>> keys;
      for (const auto &c : names)
      {
        path[name] = c;
        keys.push_back(path);
      }
      return keys;
    }

    std::string
    join(const std::vector<std::string> &path)
    {
      std::string s;
      for (const auto &p : path)
        s += (s.empty() ? "" : "/") + p;
      return s;
    }

    /// The item spans of the text of Expectations/Checks: [begin, end) of the
    /// item and of its EXPECTED number, in characters of \p checks.
    struct Span
    {
      std::size_t item_begin, item_end, number_begin, number_end;
    };

    /// Parse one item (\p checks[span.item_begin, span.item_end)); fills the
    /// number's span. \p index counts from 1 for the messages.
    Expectation
    parse_item(const std::string &checks,
               Span              &span,
               const unsigned int index,
               const std::string &task)
    {
      const std::string raw =
          checks.substr(span.item_begin, span.item_end - span.item_begin);
      Expectation e;
      e.text = collapse_blanks(raw);
      const std::string head =
          entry_path + " item " + std::to_string(index) + " '" + e.text + "'";
      // Messages stay one sentence: user_message() shortens a long one at
      // its first ". ".
      const std::string form = "write QUANTITY = EXPECTED +- TOLERANCE, TOLERANCE one "
                               "of X, X relative, auto, K auto (docs/accuracy.md)";
      AssertThrow(!e.text.empty(),
                  ExcMessage(entry_path + " item " + std::to_string(index) +
                             " is empty (a stray comma?); " + form));
      const auto eq = raw.find('='), pm = raw.find("+-");
      AssertThrow(eq != std::string::npos && pm != std::string::npos && eq < pm,
                  ExcMessage(head + " does not parse; " + form));
      e.quantity = trim_line(raw.substr(0, eq));
      AssertThrow(
          !e.quantity.empty() && e.quantity.find_first_of(" \t") == std::string::npos,
          ExcMessage(head + ": the quantity must be one summary.json key "
                            "path without blanks or '/' in a key, such as T_tr or "
                            "theory/T_tr"));
      const std::string number = raw.substr(eq + 1, pm - eq - 1);
      AssertThrow(to_number(number, e.expected),
                  ExcMessage(head + ": the expected value '" + trim_line(number) +
                             "' is not a number; " + form));
      const auto first      = number.find_first_not_of(" \t\r\n");
      span.number_begin     = span.item_begin + eq + 1 + first;
      span.number_end       = span.number_begin + trim_line(number).size();
      const auto tolerance  = split(collapse_blanks(raw.substr(pm + 2)), ' ');
      const auto n          = tolerance.size();
      double     x          = 0;
      const bool auto_alone = n == 1 && tolerance[0] == "auto";
      const bool auto_times =
          n == 2 && tolerance[1] == "auto" && to_number(tolerance[0], x);
      const bool absolute = n == 1 && to_number(tolerance[0], x);
      const bool relative =
          n == 2 && tolerance[1] == "relative" && to_number(tolerance[0], x);
      std::string shown = collapse_blanks(raw.substr(pm + 2));
      AssertThrow(
          auto_alone || auto_times || absolute || relative,
          ExcMessage(head + ": the tolerance '" + shown + "' does not parse; " + form));
      AssertThrow(x >= 0 && (!auto_times || x > 0),
                  ExcMessage(head + ": the tolerance '" + shown +
                             "' must be non-negative (a multiple of auto positive)"));
      e.kind   = (auto_alone || auto_times) ? Expectation::Tolerance::automatic
                 : relative                 ? Expectation::Tolerance::relative
                                            : Expectation::Tolerance::absolute;
      e.amount = auto_alone ? auto_multiple : x;

      if (!known_quantity(task, e.quantity))
      {
        std::vector<std::string> patterns;
        task_quantities(task, patterns);
        std::vector<std::string> names;
        for (const auto &p : patterns)
          if (p.find('*') == std::string::npos)
            names.push_back(p);
        const std::string best = closest_match(names, e.quantity, 3);
        AssertThrow(false,
                    ExcMessage(head + ": '" + e.quantity +
                               "' is not a summary.json quantity of Task = " + task +
                               (best.empty() ? std::string()
                                             : " (did you mean '" + best + "'?)") +
                               "; the keys are those of the task's summary.json, "
                               "nested ones joined by '/'"));
      }
      if (e.kind == Expectation::Tolerance::automatic)
      {
        const auto keys = estimate_keys(e.quantity);
        AssertThrow(
            std::any_of(keys.begin(),
                        keys.end(),
                        [&](const auto &k) { return known_quantity(task, join(k)); }),
            ExcMessage(head + ": auto needs the run's error estimate of '" +
                       e.quantity + "' (" + join(keys[0]) + " or " + join(keys[1]) +
                       "), which Task = " + task +
                       " does not write; give an absolute or relative tolerance"));
      }
      return e;
    }

    std::vector<Expectation>
    parse_all(const std::string &checks,
              const std::string &task,
              std::vector<Span> &spans)
    {
      std::vector<Expectation> out;
      spans.clear();
      if (trim_line(checks).empty())
        return out;
      std::size_t begin = 0;
      for (unsigned int index = 1;; ++index)
      {
        const auto comma = checks.find(',', begin);
        const auto end   = comma == std::string::npos ? checks.size() : comma;
        Span       span{begin, end, 0, 0};
        out.push_back(parse_item(checks, span, index, task));
        spans.push_back(span);
        if (comma == std::string::npos)
          break;
        begin = comma + 1;
      }
      for (std::size_t i = 0; i < out.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
          AssertThrow(out[i].quantity != out[j].quantity,
                      ExcMessage(entry_path + ": quantity '" + out[i].quantity +
                                 "' is checked twice (items " + std::to_string(j + 1) +
                                 " and " + std::to_string(i + 1) + "); keep one"));
      return out;
    }

    /// The node at \p path in \p summary, or nullptr.
    const nlohmann::json *
    find(const nlohmann::json &summary, const std::vector<std::string> &path)
    {
      const nlohmann::json *node = &summary;
      for (const auto &p : path)
      {
        if (node->is_object() && node->contains(p))
          node = &(*node)[p];
        else if (node->is_array() && !p.empty() &&
                 p.find_first_not_of("0123456789") == std::string::npos &&
                 std::stoul(p) < node->size())
          node = &(*node)[std::stoul(p)];
        else
          return nullptr;
      }
      return node;
    }

    /// The run's own error estimate of \p quantity: QUANTITY_error, else
    /// QUANTITY_stderr; for a `value` key its siblings error, stderr; for an
    /// array element the same of the array, at the element's index.
    const nlohmann::json *
    find_estimate(const nlohmann::json &summary,
                  const std::string    &quantity,
                  std::string          &key)
    {
      for (const auto &path : estimate_keys(quantity))
      {
        const auto *node = find(summary, path);
        if (node != nullptr && node->is_number())
        {
          key = join(path);
          return node;
        }
      }
      return nullptr;
    }

    std::string
    format(const double x, const int digits)
    {
      char buffer[64];
      std::snprintf(buffer, sizeof(buffer), "%.*g", digits, x);
      return buffer;
    }

    /// \p x with the fewest digits (at least 6) that keep it within a
    /// thousandth of \p tolerance (all 17 for a zero tolerance).
    std::string
    shortest(const double x, const double tolerance)
    {
      for (int digits = 6; digits < 17; ++digits)
      {
        const std::string s = format(x, digits);
        if (tolerance > 0 &&
            std::abs(std::strtod(s.c_str(), nullptr) - x) <= 1e-3 * tolerance)
          return s;
      }
      return format(x, 17);
    }

    /// Expectations/Checks as the scene file itself writes it: the entry's
    /// value with, for each of its characters, its offset in the file.
    struct Located
    {
      bool                     found = false;
      std::string              value;
      std::vector<std::size_t> offsets;
      unsigned int             line = 0;
    };

    /// Expectations/Checks in the text of a scene file, as deal.II reads it
    /// (the last setting wins).
    Located
    locate_checks(const std::string &content)
    {
      Located result;
      for (const auto &statement : prm_statements(content))
        if (statement.kind == PrmStatement::Kind::set && statement.has_value &&
            statement.path.size() == 1 && statement.path[0] == "Expectations" &&
            statement.name == "Checks")
        {
          result.found   = true;
          result.value   = statement.value;
          result.offsets = statement.value_offsets;
          result.line    = statement.first_line;
        }
      return result;
    }

    /// The offset in \p text of physical line \p line (from 1); the text's
    /// size past its last line.
    std::size_t
    line_offset(const std::string &text, const unsigned int line)
    {
      std::size_t offset = 0;
      for (unsigned int l = 1; l < line && offset < text.size(); ++l)
      {
        const auto end = text.find('\n', offset);
        offset         = end == std::string::npos ? text.size() : end + 1;
      }
      return offset;
    }

    /// Set Expectations/Recorded by in the scene text \p content to \p value:
    /// the lines of the statement that sets it rewritten (our own entry, so
    /// its layout need not be kept), else a line added after those of
    /// Checks, indented as Checks is.
    void
    write_recorded_by(std::string &content, const std::string &value)
    {
      const auto          statements = prm_statements(content);
      const PrmStatement *checks = nullptr, *recorded = nullptr;
      for (const auto &statement : statements)
        if (statement.kind == PrmStatement::Kind::set && statement.path.size() == 1 &&
            statement.path[0] == "Expectations")
        {
          if (statement.name == "Checks")
            checks = &statement;
          else if (statement.name == "Recorded by")
            recorded = &statement;
        }
      AssertThrow(checks != nullptr,
                  ExcMessage(entry_path + " is no longer set in the scene file"));
      const PrmStatement &at     = recorded != nullptr ? *recorded : *checks;
      const std::size_t   begin  = line_offset(content, at.first_line);
      const std::size_t   blanks = content.find_first_not_of(" \t", begin);
      const std::string   line =
          content.substr(begin, std::min(blanks, content.size()) - begin) +
          "set Recorded by = " + value + "\n";
      const std::size_t end = line_offset(content, at.last_line + 1);
      if (recorded != nullptr)
        content.replace(begin, end - begin, line);
      else if (end == content.size() && !content.empty() && content.back() != '\n')
        content += "\n" + line; // Checks ends the file without a line end
      else
        content.insert(end, line);
    }

    std::string
    read_text(const std::string &file)
    {
      std::string text;
      AssertThrow(read_prm_text(file, text),
                  ExcMessage("scene file '" + file + "' cannot be read."));
      return text;
    }
  } // namespace

  void
  declare_expectation_parameters(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Expectations");
    prm.declare_entry(
        "Checks",
        "",
        dealii::Patterns::Anything(),
        "Regression checks of the run's results, read by granbath --check and "
        "rewritten by --record: a comma-separated list of QUANTITY = EXPECTED +- "
        "TOLERANCE, QUANTITY a summary.json key (nested keys joined by '/', "
        "e.g. theory/T_tr), TOLERANCE X (absolute), X relative, auto (4 times "
        "the run's own error estimate QUANTITY_error or QUANTITY_stderr) or K "
        "auto (K times it). Empty: no checks.");
    prm.declare_entry(
        "Recorded by",
        "",
        dealii::Patterns::Anything(),
        "The build that recorded the expected values, written by granbath --record "
        "(granbath VERSION (commit HASH[, dirty])); granbath --check prints a note "
        "when it is not the build that checks. Empty: not known (a baseline "
        "recorded before the entry existed; no note).");
    prm.leave_subsection();
  }

  std::string
  parse_recorded_by(dealii::ParameterHandler &prm)
  {
    prm.enter_subsection("Expectations");
    const std::string recorded = trim_line(prm.get("Recorded by"));
    prm.leave_subsection();
    return recorded;
  }

  std::string
  recorded_by_note(const std::string &recorded, const std::string &current)
  {
    if (recorded.empty() || recorded == current)
      return "";
    return "granbath: note: the expectations were recorded by " + recorded +
           "; this is " + current +
           " (a difference may come from the code, not the scene)";
  }

  std::vector<Expectation>
  parse_expectations(const std::string &checks, const std::string &task)
  {
    std::vector<Span> spans;
    return parse_all(checks, task, spans);
  }

  std::vector<Expectation>
  parse_expectations(dealii::ParameterHandler &prm, const std::string &task)
  {
    prm.enter_subsection("Expectations");
    const std::string checks = prm.get("Checks");
    prm.leave_subsection();
    return parse_expectations(checks, task);
  }

  bool
  known_quantity(const std::string &task, const std::string &quantity)
  {
    std::vector<std::string> patterns;
    if (!task_quantities(task, patterns))
      return true; // a task without a table: checked after the run
    const auto is_known = [&](const std::string &q)
    {
      return std::any_of(patterns.begin(),
                         patterns.end(),
                         [&](const std::string &p) { return matches(p, q); });
    };
    return is_known(quantity);
  }

  std::vector<CheckResult>
  evaluate_expectations(const std::vector<Expectation> &expectations,
                        const nlohmann::json           &summary)
  {
    std::vector<CheckResult> results;
    for (std::size_t i = 0; i < expectations.size(); ++i)
    {
      const auto       &e = expectations[i];
      const std::string head =
          entry_path + " item " + std::to_string(i + 1) + " '" + e.text + "'";
      const auto *node = find(summary, split(e.quantity, '/'));
      AssertThrow(node != nullptr,
                  ExcMessage(head + ": this run's summary.json has no '" + e.quantity +
                             "'; check the spelling against the run's summary.json"));
      AssertThrow(!node->is_null(),
                  ExcMessage(head + ": '" + e.quantity +
                             "' is null in this run's summary.json (not computed for "
                             "this scene); check another quantity"));
      AssertThrow(
          node->is_number(),
          ExcMessage(head + ": '" + e.quantity + "' is " + node->type_name() +
                     ", not a number; --check compares numbers (nested keys "
                     "with '/', array elements by index, such as mean_velocity/0)"));
      CheckResult r{&e, node->get<double>(), 0, 0, false};
      switch (e.kind)
      {
      case Expectation::Tolerance::absolute:
        r.tolerance = e.amount;
        break;
      case Expectation::Tolerance::relative:
        r.tolerance = e.amount * std::abs(e.expected);
        break;
      case Expectation::Tolerance::automatic:
      {
        std::string key;
        const auto *estimate = find_estimate(summary, e.quantity, key);
        AssertThrow(estimate != nullptr,
                    ExcMessage(head + ": auto needs the run's error estimate of '" +
                               e.quantity + "' (" + e.quantity + "_error or " +
                               e.quantity +
                               "_stderr), and this run's summary.json has none; "
                               "give an absolute or relative tolerance"));
        r.tolerance = e.amount * std::abs(estimate->get<double>());
        break;
      }
      }
      const double difference = std::abs(r.value - e.expected);
      r.deviation             = r.tolerance > 0   ? difference / r.tolerance
                                : difference == 0 ? 0.0
                                                  : HUGE_VAL;
      r.pass                  = difference <= r.tolerance;
      results.push_back(r);
    }
    return results;
  }

  void
  print_check_table(const std::vector<CheckResult> &results, std::ostream &out)
  {
    std::size_t width = 8;
    for (const auto &r : results)
      width = std::max(width, r.expectation->quantity.size());
    std::ostringstream table;
    table << std::left << std::setw(width + 2) << "quantity" << std::setw(19) << "value"
          << std::setw(19) << "expected" << std::setw(24) << "tolerance"
          << std::setw(11) << "deviation"
          << "result\n";
    std::vector<std::string> failed;
    for (const auto &r : results)
    {
      const auto &e         = *r.expectation;
      std::string tolerance = format(r.tolerance, 3);
      if (e.kind == Expectation::Tolerance::relative)
        tolerance += " (" + format(e.amount, 3) + " rel)";
      else if (e.kind == Expectation::Tolerance::automatic)
        tolerance += " (" + format(e.amount, 3) + " x est.)";
      std::ostringstream deviation;
      deviation << std::fixed << std::setprecision(2) << r.deviation;
      table << std::setw(width + 2) << e.quantity << std::setw(19)
            << format(r.value, 12) << std::setw(19) << format(e.expected, 12)
            << std::setw(24) << tolerance << std::setw(11) << deviation.str()
            << (r.pass ? "pass" : "FAIL") << "\n";
      if (!r.pass)
        failed.push_back(e.quantity);
    }
    out << table.str();
    if (failed.empty())
      out << "granbath: check passed: all " << results.size() << " expectations hold\n";
    else
    {
      out << "granbath: check FAILED: ";
      for (std::size_t i = 0; i < failed.size(); ++i)
        out << (i ? ", " : "") << failed[i];
      out << " (" << failed.size() << " of " << results.size()
          << " expectations outside their tolerance)\n";
    }
  }

  void
  check_recordable(const std::string &scene_file)
  {
    const Located located = locate_checks(read_text(scene_file));
    AssertThrow(located.found,
                ExcMessage(entry_path + " is not set in " + scene_file +
                           " itself (an included file sets it); --record rewrites "
                           "only the scene file: move the entry into it"));
    std::ofstream probe(scene_file, std::ios::app);
    AssertThrow(probe.good(),
                ExcMessage("--record: scene file '" + scene_file +
                           "' is not writable; make it writable or copy it"));
    const auto dir = std::filesystem::absolute(scene_file).parent_path();
    const auto tmp = dir / (".granbath-record-probe");
    {
      std::ofstream t(tmp);
      AssertThrow(t.good(),
                  ExcMessage("--record: the directory of '" + scene_file +
                             "' is not writable (the scene is replaced atomically "
                             "through a temporary file beside it)"));
    }
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
  }

  void
  record_expectations(const std::string              &scene_file,
                      const std::vector<CheckResult> &results,
                      const std::string              &recorded_by)
  {
    std::string   content = read_text(scene_file);
    const Located located = locate_checks(content);
    AssertThrow(located.found,
                ExcMessage(entry_path + " is not set in " + scene_file + " itself"));
    std::vector<Span> spans;
    parse_all(located.value, "", spans);
    AssertThrow(spans.size() == results.size(),
                ExcMessage(entry_path + " in " + scene_file +
                           " changed during the run; run --record again"));
    // Replace from the last item to the first so that earlier offsets stay.
    for (std::size_t i = spans.size(); i-- > 0;)
    {
      const auto &s = spans[i];
      AssertThrow(s.number_end > s.number_begin &&
                      located.offsets[s.number_end - 1] -
                              located.offsets[s.number_begin] ==
                          s.number_end - 1 - s.number_begin,
                  ExcMessage(entry_path + " item " + std::to_string(i + 1) +
                             ": its expected value is split over two lines; keep it "
                             "on one"));
      const auto &r = results[i];
      // A relative tolerance applies to the new value.
      const double tolerance = r.expectation->kind == Expectation::Tolerance::relative
                                   ? r.expectation->amount * std::abs(r.value)
                                   : r.tolerance;
      content.replace(located.offsets[s.number_begin],
                      s.number_end - s.number_begin,
                      shortest(r.value, tolerance));
    }
    write_recorded_by(content, recorded_by);
    write_file_atomically(scene_file, content);
  }
} // namespace granbath
