// granbath._core: the C++ core behind the Python package granbath
// (python/granbath/__init__.py, docs/python.md). It holds a scene's
// parameter handler, runs scenes through the same run_scene() as the command
// line and hands back the summary and the data files' text; the package
// turns them into dicts and numpy arrays.

#include <app/provenance.h>
#include <app/run.h>
#include <app/scene.h>
#include <kernels/interrupt.h>

#include <deal.II/base/exceptions.h>
#include <deal.II/base/parameter_handler.h>

#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <csignal>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace py = pybind11;

namespace granbath::python
{
  /// A scene's parameters as the command line would read them: declared,
  /// read from a file (includes relative to it) and set entry by entry.
  class Parameters
  {
  public:
    Parameters() : prm(std::make_unique<dealii::ParameterHandler>())
    {
      declare_scene_parameters(*prm);
    }

    void
    read_file(const std::string &name)
    {
      read_scene_file(*prm, name);
      file = name;
    }

    /// Scene text as a .prm file holds it (includes relative to the
    /// working directory, as deal.II reads them).
    void
    read_text(const std::string &text)
    {
      prm->parse_input_from_string(text);
    }

    void
    set(const std::string &path, const std::string &value)
    {
      if (parameter_pattern(*prm, path).empty())
        throw std::invalid_argument("'" + path +
                                    "' is not a scene entry (granbath "
                                    "--print-parameters lists them)");
      set_parameter(*prm, path, value);
    }

    std::string
    get(const std::string &path) const
    {
      if (parameter_pattern(*prm, path).empty())
        throw std::invalid_argument("'" + path + "' is not a scene entry");
      std::vector<std::string> parts;
      std::istringstream       in(path);
      for (std::string part; std::getline(in, part, '/');)
        parts.push_back(part);
      const std::string entry = parts.back();
      parts.pop_back();
      return prm->get(parts, entry);
    }

    std::string
    text() const
    {
      std::ostringstream out;
      prm->print_parameters(out, dealii::ParameterHandler::ShortPRM);
      return out.str();
    }

    /// The scene the run would see, with every check of the command line.
    Scene
    scene() const
    {
      Scene s        = parse_scene(*prm);
      s.file         = file;
      s.expectations = parse_expectations(*prm, s.task);
      s.recorded_by  = parse_recorded_by(*prm);
      return s;
    }

    std::vector<std::string>
    paths() const
    {
      return parameter_paths(*prm);
    }

    std::string file; ///< the .prm the scene was read from, or empty

  private:
    // The scene keeps a pointer to it (FeSettings::parameters): it must not move.
    std::unique_ptr<dealii::ParameterHandler> prm;
  };

  /// granbath's SIGINT/SIGTERM handlers while a run is in progress (the
  /// solver polls the flag they set), Python's own before and after: a
  /// Ctrl-C stops the run as it stops the command line. Runs go one at a
  /// time (run_captured), so one scope is active at most.
  class SignalScope
  {
  public:
    SignalScope()
    {
      sigaction(SIGINT, nullptr, &saved_int);
      sigaction(SIGTERM, nullptr, &saved_term);
      request_interrupt(0);
      install_interrupt_handlers();
    }
    ~SignalScope()
    {
      sigaction(SIGINT, &saved_int, nullptr);
      sigaction(SIGTERM, &saved_term, nullptr);
      request_interrupt(0);
    }
    SignalScope(const SignalScope &) = delete;
    SignalScope &
    operator=(const SignalScope &) = delete;

  private:
    struct sigaction saved_int, saved_term;
  };

  /// The capture as Python objects: {"summary": JSON text, "files": {name:
  /// text}, "name": ..., "points": [...]}.
  py::dict
  to_python(const RunCapture &capture)
  {
    py::dict out;
    out["summary"] = capture.summary.dump();
    py::dict files;
    for (const auto &[name, content] : capture.files)
      files[py::str(name)] = py::bytes(content);
    out["files"] = files;
    out["name"]  = capture.name;
    py::list points;
    for (const auto &p : capture.points)
      points.append(to_python(p));
    out["points"] = points;
    return out;
  }

  /// Run \p scene with \p options (capture set) with the GIL released;
  /// errors become the Python exceptions the package documents.
  py::dict
  run_captured(const Scene &scene, RunOptions options)
  {
    RunCapture capture;
    options.capture = &capture;
    std::exception_ptr error;
    std::string        incomplete;
    {
      py::gil_scoped_release release;
      // One run at a time in a process: runs in two threads at once gave
      // wrong answers (two concurrent M = 100 evolves took 70 to 8218 steps
      // where one alone takes 70, one with a negative P), which points at a
      // library the solve calls without a lock (docs/python.md). The GIL
      // stays released: other Python threads go on.
      static std::mutex                 one_run;
      const std::lock_guard<std::mutex> lock(one_run);
      const SignalScope                 signals;
      try
      {
        run_scene(scene, options);
      }
      catch (const RunIncomplete &e)
      {
        incomplete = e.what(); // the outputs are complete: return them
      }
      catch (...)
      {
        error = std::current_exception();
      }
    }
    if (error)
      std::rethrow_exception(error);
    py::dict out      = to_python(capture);
    out["incomplete"] = incomplete;
    return out;
  }

  py::dict
  run(const Parameters                 &parameters,
      const std::optional<std::string> &output,
      const bool                        quiet)
  {
    // The run's own handler: the tasks read it as they go, and the Python
    // object may be set, or run, in another thread meanwhile.
    Parameters own;
    own.read_text(parameters.text());
    own.file          = parameters.file;
    const Scene scene = own.scene();
    RunOptions  options;
    options.output_directory = output.value_or("");
    options.write_files      = output.has_value();
    options.quiet            = quiet;
    return run_captured(scene, options);
  }

  /// Continue the interrupted run in \p directory, as granbath --resume.
  py::dict
  resume(const std::string &directory, const bool quiet)
  {
    dealii::ParameterHandler prm;
    declare_scene_parameters(prm);
    const Scene scene = checkpoint_scene(prm, read_checkpoint(directory));
    RunOptions  options;
    options.output_directory = directory;
    options.resume           = true;
    options.quiet            = quiet;
    return run_captured(scene, options);
  }

  std::string
  version()
  {
    std::ostringstream out;
    print_version(out);
    return out.str();
  }
} // namespace granbath::python

PYBIND11_MODULE(_core, m)
{
  using namespace granbath;
  using namespace granbath::python;
  m.doc() = "The C++ core of granbath (docs/python.md); use the package granbath.";
  dealii::deal_II_exceptions::disable_abort_on_exception();
  set_build_commit(executable_commit());

  // The command line's one-line messages: bad input and failed runs.
  py::register_exception_translator(
      [](std::exception_ptr p)
      {
        try
        {
          if (p)
            std::rethrow_exception(p);
        }
        catch (const RunInterrupted &e)
        {
          PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
        }
        catch (const std::exception &e)
        {
          PyErr_SetString(PyExc_ValueError, user_message(e).c_str());
        }
      });

  py::class_<Parameters>(m, "Parameters")
      .def(py::init<>())
      .def("read_file", &Parameters::read_file)
      .def("read_text", &Parameters::read_text)
      .def("set", &Parameters::set)
      .def("get", &Parameters::get)
      .def("text", &Parameters::text)
      .def("paths", &Parameters::paths)
      .def("validate", [](const Parameters &p) { return p.scene().warnings; })
      .def_readonly("file", &Parameters::file);
  m.def("run", &run, py::arg("parameters"), py::arg("output"), py::arg("quiet"));
  m.def("resume", &resume, py::arg("directory"), py::arg("quiet"));
  m.def("version", &version);
}
