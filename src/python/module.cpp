// The Python module crbm._crbm (imported by the package crbm): the library's own API with NumPy
// arrays in and out. A front end like the command line and the C API: it converts arguments,
// releases the GIL while the device works and translates errors; the library does the work
// (TrainingRun, Generator, MotionStream, the evaluation's reports).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/files.hpp"
#include "crbm/generation.hpp"
#include "crbm/io.hpp"
#include "crbm/model_factory.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/bvh.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/motion/foot_cleanup.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/motion/motion_stream.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/motion/training_data.hpp"
#include "crbm/motion/viewer.hpp"
#include "crbm/motion_quality.hpp"
#include "crbm/registry.hpp"
#include "crbm/text.hpp"
#include "crbm/version.hpp"
#include "crbm/workflow.hpp"

namespace py = pybind11;
using namespace crbm;

namespace {

// ---- errors -------------------------------------------------------------------------------------

// The exception classes, created once at import and kept for the life of the process.
struct ErrorClasses {
  PyObject* error = nullptr;
  PyObject* invalid_argument = nullptr;
  PyObject* format_error = nullptr;
  PyObject* device_error = nullptr;
  PyObject* build_error = nullptr;
  PyObject* backend_load_error = nullptr;
  PyObject* training_diverged = nullptr;
};
ErrorClasses g_errors;

PyObject* new_error_class(py::module_& m, const char* name, PyObject* bases, const char* doc) {
  const std::string full = std::string("crbm.") + name;
  PyObject* cls = PyErr_NewExceptionWithDoc(full.c_str(), doc, bases, nullptr);
  if (!cls) throw py::error_already_set();
  Py_INCREF(cls);
  m.add_object(name, py::handle(cls));
  return cls;
}

// Raises `cls(message)` with attributes.
void raise(PyObject* cls, const char* message,
           const std::vector<std::pair<const char*, py::object>>& attributes = {}) {
  py::object exc = py::reinterpret_steal<py::object>(PyObject_CallFunction(cls, "s", message));
  if (!exc) return;  // the call set its own error
  for (const auto& [name, value] : attributes) exc.attr(name) = value;
  PyErr_SetObject(cls, exc.ptr());
}

void translate(std::exception_ptr p) {
  try {
    if (p) std::rethrow_exception(p);
  } catch (const FormatError& e) {
    raise(g_errors.format_error, e.what(),
          {{"file", py::str(e.file())}, {"line", py::int_(e.line())}});
  } catch (const DeviceError& e) {
    raise(
        g_errors.device_error, e.what(),
        {{"code", py::int_(e.code())}, {"call", py::str(e.call())}, {"where", py::str(e.where())}});
  } catch (const BuildError& e) {
    raise(g_errors.build_error, e.what(), {{"log", py::str(e.log())}});
  } catch (const BackendLoadError& e) {
    raise(g_errors.backend_load_error, e.what());
  } catch (const TrainingDiverged& e) {
    raise(g_errors.training_diverged, e.what());
  } catch (const InvalidArgument& e) {
    raise(g_errors.invalid_argument, e.what());
  } catch (const Error& e) {
    raise(g_errors.error, e.what());
  }
}

// ---- arrays -------------------------------------------------------------------------------------

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string dim_text(std::int64_t d) { return d < 0 ? "n" : std::to_string(d); }

// `obj` as a C-contiguous 2-D array of T with `cols` columns (-1: any) and at least `min_rows`
// rows: TypeError for what is not numeric, ValueError naming the expected shape otherwise.
template <class Array>
Array matrix(const py::handle& obj, const std::string& what, std::int64_t cols,
             std::int64_t min_rows = 0) {
  if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj)) {
    throw py::type_error(what + " must be a numeric array of shape (frames, " + dim_text(cols) +
                         "), not a string");
  }
  Array a = Array::ensure(obj);
  if (!a) {
    throw py::type_error(what + " must be a numeric array of shape (frames, " + dim_text(cols) +
                         "), got " + std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  if (a.ndim() != 2 || (cols >= 0 && a.shape(1) != cols) || a.shape(0) < min_rows) {
    throw py::value_error(
        what + " must have shape (frames, " + dim_text(cols) + ")" +
        (min_rows > 0 ? " with at least " + std::to_string(min_rows) + " frames" : std::string()) +
        ", got " + shape_text(a));
  }
  return a;
}

template <class T>
py::array_t<T> to_array(const std::vector<T>& values, std::int64_t rows, std::int64_t cols) {
  py::array_t<T> out({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)});
  std::copy(values.begin(), values.begin() + rows * cols, out.mutable_data());
  return out;
}

template <class T, class Array>
std::vector<T> to_vector(const Array& a) {
  return std::vector<T>(a.data(), a.data() + a.size());
}

// A keyword value as text: a hyperparameter (the factory's) or a training setting.
std::string hyper_text(const std::string& key, const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "1" : "0";
  if (py::isinstance<py::int_>(v)) return std::to_string(v.cast<long long>());
  if (py::isinstance<py::float_>(v)) {
    std::ostringstream s;
    s.precision(9);
    s << v.cast<double>();
    return s.str();
  }
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  throw py::type_error("'" + key + "' must be a number, a bool or a string");
}

// A training setting's value as text: floats as Python's shortest text that reads back the same
// double (repr), the rest as hyper_text.
std::string setting_text(const std::string& key, const py::handle& v) {
  if (py::isinstance<py::float_>(v)) return py::repr(v).cast<std::string>();
  return hyper_text(key, v);
}

Hyperparameters hyperparameters(const py::dict& given) {
  Hyperparameters h;
  for (const auto& [k, v] : given) h[py::str(k)] = hyper_text(py::str(k), v);
  return h;
}

// FileNotFoundError naming `path` when it does not exist (the library's own error says less).
using Path = std::filesystem::path;
std::vector<std::string> strings(const std::vector<Path>& paths) {
  std::vector<std::string> out;
  for (const auto& p : paths) out.push_back(p.string());
  return out;
}

void need_file(const Path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    errno = ENOENT;
    PyErr_SetFromErrnoWithFilename(PyExc_FileNotFoundError, path.c_str());
    throw py::error_already_set();
  }
}

py::object json_value(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

// ---- backends -----------------------------------------------------------------------------------

// A backend and the lock that lets one call at a time use it while the GIL is released.
struct PyBackend {
  std::unique_ptr<Backend> backend;
  std::mutex mutex;
};
using BackendRef = std::shared_ptr<PyBackend>;

// The process-wide backend of a name (created at first use, kept for the life of the process).
// The GIL is released before the cache's lock is taken: a thread waiting for the lock must not
// hold the GIL that the thread creating a backend needs back.
BackendRef shared_backend(const std::string& name) {
  py::gil_scoped_release nogil;
  static std::mutex lock;
  static auto* cache = new std::map<std::string, BackendRef>();  // never destroyed: used at exit
  const std::string key = name.empty() ? Registry::instance().selected_name()
                                       : Registry::instance().canonical_name(name);
  std::lock_guard<std::mutex> guard(lock);
  BackendRef& slot = (*cache)[key];
  if (!slot) {
    auto b = std::make_shared<PyBackend>();
    b->backend = create_backend(key, BackendOptions::from_env());
    slot = b;
  }
  return slot;
}

BackendRef resolve_backend(const py::object& arg) {
  if (arg.is_none()) return shared_backend("");
  if (py::isinstance<py::str>(arg)) return shared_backend(arg.cast<std::string>());
  if (py::isinstance<PyBackend>(arg)) return arg.cast<BackendRef>();
  throw py::type_error("backend must be None, a name (\"cpu\", \"opencl\") or a crbm.Backend");
}

// Runs f with the GIL released and the backend locked.
template <class F>
auto on_device(PyBackend& b, F&& f) {
  py::gil_scoped_release nogil;
  std::lock_guard<std::mutex> guard(b.mutex);
  return f();
}

py::dict device_dict(const DeviceInfo& d) {
  py::dict out;
  out["backend"] = d.backend;
  out["index"] = d.index;
  out["name"] = d.name;
  out["platform"] = d.platform;
  out["kind"] = d.kind;
  out["version"] = d.version;
  out["compute_units"] = d.compute_units;
  out["memory_bytes"] = d.memory_bytes;
  return out;
}

// ---- models -------------------------------------------------------------------------------------

struct PyModel {
  BackendRef backend;
  std::unique_ptr<ModelBundle> bundle;  // a stable address: generators refer to it
  ModelBundle& b() const { return *bundle; }
};
using ModelRef = std::shared_ptr<PyModel>;

ModelRef wrap(BackendRef backend, ModelBundle bundle) {
  auto m = std::make_shared<PyModel>();
  m->backend = std::move(backend);
  m->bundle = std::make_unique<ModelBundle>(std::move(bundle));
  return m;
}

const FeaturePipeline& pipeline_of(const PyModel& m) {
  if (!m.b().has_pipeline) {
    throw InvalidArgument(
        "this model was trained on feature files and has no skeleton: use generate_features()");
  }
  return m.b().pipeline;
}

// The label schedule of generate()'s keywords: one of style, blend, transition, labels.
LabelSchedule schedule_of(ModelBundle& b, const py::object& style, const py::object& blend,
                          const py::object& transition, int crossfade, const py::object& labels) {
  const int given = !style.is_none() + !blend.is_none() + !transition.is_none() + !labels.is_none();
  if (given > 1) throw py::value_error("give one of style, blend, transition, labels");
  const std::int64_t L = b.label_dim();
  if (L == 0) {
    if (given) throw InvalidArgument("this " + b.type + " takes no style labels");
    return {};
  }
  if (!style.is_none()) {
    if (py::isinstance<py::int_>(style)) return LabelSchedule::style(L, style.cast<int>());
    return LabelSchedule::style(L, style_index(b.styles, style.cast<std::string>()));
  }
  if (!blend.is_none()) {
    std::vector<std::pair<int, double>> weights;
    const py::object items = py::isinstance<py::dict>(blend) ? blend.attr("items")() : blend;
    for (const auto& item : items) {
      const auto pair = item.cast<std::pair<std::string, double>>();
      weights.push_back({style_index(b.styles, pair.first), pair.second});
    }
    return LabelSchedule::blend(L, weights);
  }
  if (!transition.is_none()) {
    std::vector<LabelSchedule::Key> keys;
    for (const auto& item : transition) {
      const auto pair = item.cast<std::pair<std::string, std::int64_t>>();
      keys.push_back({pair.second, style_index(b.styles, pair.first)});
    }
    return LabelSchedule::transition(L, keys, crossfade);
  }
  if (!labels.is_none()) {
    const FloatArray a = FloatArray::ensure(labels);
    if (!a || a.ndim() != 1 || a.shape(0) != L) {
      throw py::value_error("labels must be " + std::to_string(L) + " numbers (one per label)");
    }
    return LabelSchedule::values(to_vector<float>(a));
  }
  return LabelSchedule::style(L, 0);
}

SamplerConfig sampler_config(const ModelBundle& b, std::uint64_t seed, const py::object& gibbs,
                             const py::object& init_noise) {
  SamplerConfig sc = SamplerConfig::for_model(b.type);
  sc.seed = seed;
  if (!gibbs.is_none()) {
    sc.gibbs_steps = gibbs.cast<int>();
    if (sc.gibbs_steps < 0) throw py::value_error("gibbs must be >= 0");
  }
  if (!init_noise.is_none()) {
    sc.init_noise = init_noise.cast<float>();
    if (!(sc.init_noise >= 0) || !std::isfinite(sc.init_noise))
      throw py::value_error("init_noise must be >= 0");
  }
  return sc;
}

// Where generation starts: nothing (the style's seed), a history array (history x D, normalised
// features), a Motion or a BVH path to continue.
struct Start {
  bool given = false;
  std::vector<float> history;
  ModelBundle::Continuation continuation;
  bool continues = false;
};

Start start_of(ModelBundle& b, const py::object& init) {
  Start s;
  if (init.is_none()) return s;
  s.given = true;
  if (py::isinstance<py::str>(init) || py::hasattr(init, "__fspath__") ||
      py::isinstance<Motion>(init)) {
    const Motion clip =
        py::isinstance<Motion>(init) ? init.cast<Motion>() : read_bvh(init.cast<Path>().string());
    s.continuation = b.continuation(clip);
    s.history = s.continuation.history;
    s.continues = true;
    return s;
  }
  const auto a = matrix<FloatArray>(init, "init", b.frame_dim());
  if (a.shape(0) != b.history_frames()) {
    throw py::value_error("init must have shape (" + std::to_string(b.history_frames()) + ", " +
                          std::to_string(b.frame_dim()) +
                          ") (the model's history, normalised features), got " + shape_text(a));
  }
  s.history = to_vector<float>(a);
  return s;
}

// A generator of `streams` streams following `schedule` from `start` (the style's seed when none).
Generator start_generator(ModelBundle& b, std::int64_t streams, const SamplerConfig& sc,
                          LabelSchedule schedule, const Start& start) {
  Generator g = b.generator(streams, sc);
  g.set_schedule(std::move(schedule));
  if (start.given) {
    g.set_history(start.history);
  } else {
    g.reseed();
  }
  return g;
}

// ---- streaming generation -----------------------------------------------------------------------

struct PyStream {
  ModelRef model;
  std::unique_ptr<Generator> generator;
  std::unique_ptr<MotionStream> motion;
  std::vector<float> features;  // the last frame's
};

// ---- training -----------------------------------------------------------------------------------

struct PyTraining {
  BackendRef backend;
  std::unique_ptr<TrainingRun> run;
  std::string checkpoint;
  TrainingRun& r() {
    if (!run) throw InvalidArgument("this training has returned its model (finish() was called)");
    return *run;
  }
};

py::dict epoch_dict(const RunEpoch& e) {
  py::dict d;
  d["epoch"] = e.report.epoch;
  d["epochs"] = e.report.epochs;
  d["layer"] = e.layer;
  d["stage"] = e.stage;
  d["reconstruction_error"] = e.report.reconstruction_error;
  d["parameter_norm"] = e.report.parameter_norm;
  d["seconds"] = e.report.seconds;
  d["elapsed_seconds"] = e.report.elapsed_seconds;
  d["batches"] = e.report.batches;
  d["frames"] = e.report.frames;
  d["extra_rows"] = e.report.extra_rows;
  d["averaged_steps"] = e.report.averaged_steps;
  d["repeats"] = e.report.repeats;
  d["repeated_from"] = e.report.repeated_from;
  d["rate_halvings"] = e.report.rate_halvings;
  d["rate_fraction"] = e.report.rate_fraction;
  d["halved_until"] = e.report.halved_until;
  d["warning"] = divergence_warning(e.stage, e.report);
  d["checkpointed"] = e.checkpointed;
  d["validation"] = e.validated ? py::object(py::float_(e.validation)) : py::none();
  d["best_validation"] = e.validated ? py::object(py::float_(e.best_validation)) : py::none();
  d["best_epoch"] = e.validated ? py::object(py::int_(e.best_epoch)) : py::none();
  d["stopped_by_patience"] = e.patience_ran_out;
  return d;
}

const TrainingData& data_of(const py::handle& obj) {
  if (!py::isinstance<TrainingData>(obj)) {
    throw py::type_error(
        "data must be a crbm.Dataset (crbm.load_data, crbm.dataset or crbm.synthetic_gaits)");
  }
  return obj.cast<const TrainingData&>();
}

}  // namespace

PYBIND11_MODULE(_crbm, m) {
  m.doc() = "crbm's native module: use the package crbm, which re-exports it.";
  m.attr("__version__") = CRBM_VERSION_STRING;

  // Errors: crbm.Error and its subclasses, each with the library's message.
  PyObject* base =
      new_error_class(m, "Error", PyExc_RuntimeError, "Base of every error crbm raises.");
  g_errors.error = base;
  {
    py::tuple bases = py::make_tuple(py::handle(base), py::handle(PyExc_ValueError));
    g_errors.invalid_argument =
        new_error_class(m, "InvalidArgument", bases.ptr(),
                        "A bad argument, shape, name or option (also a ValueError).");
  }
  g_errors.format_error = new_error_class(m, "FormatError", base,
                                          "A damaged file or one of another format; .file and "
                                          ".line locate the problem (line 0: none).");
  g_errors.device_error = new_error_class(m, "DeviceError", base,
                                          "A device call failed; .code is the backend's status, "
                                          ".call the API function, .where crbm's source location.");
  g_errors.build_error = new_error_class(
      m, "BuildError", base, "A device program failed to compile; .log is the build log.");
  g_errors.backend_load_error = new_error_class(
      m, "BackendLoadError", base,
      "A backend could not be created: unknown name, plugin missing or incompatible, no device.");
  g_errors.training_diverged =
      new_error_class(m, "TrainingDiverged", base,
                      "Training produced NaN or Inf; checkpoints written before stay good.");
  py::register_exception_translator(&translate);

  // ---- backends ----
  py::class_<PyBackend, BackendRef>(m, "Backend",
                                    "A compute backend. Functions that take backend= accept a name "
                                    "(one shared backend per name for the "
                                    "process) or a Backend of your own; None means CRBM_BACKEND "
                                    "(default cpu), set up by the environment "
                                    "(CRBM_OPENCL_DEVICE, CRBM_CPU_THREADS, ...).")
      .def(py::init([](const std::string& name) {
             auto b = std::make_shared<PyBackend>();
             py::gil_scoped_release nogil;
             b->backend = name.empty() ? create_backend_from_env()
                                       : create_backend(name, BackendOptions::from_env());
             return b;
           }),
           py::arg("name") = "", "A new backend by name (\"cpu\", \"opencl\"; \"\": CRBM_BACKEND).")
      .def_property_readonly(
          "name", [](const PyBackend& b) { return b.backend->name(); }, "\"cpu\" or \"opencl\".")
      .def_property_readonly(
          "device", [](const PyBackend& b) { return device_dict(b.backend->device()); },
          "The device as a dict (name, platform, kind, version, compute_units, memory_bytes).")
      .def("__repr__", [](const PyBackend& b) {
        return "<crbm.Backend " + b.backend->name() + ": " + b.backend->device().name + ">";
      });

  m.def(
      "backend", [](const std::string& name) { return shared_backend(name); }, py::arg("name") = "",
      "The process-wide backend of a name (\"\": the one CRBM_BACKEND selects), created at first "
      "use.");
  m.def(
      "backends",
      [] {
        py::list out;
        for (const BackendStatus& s : Registry::instance().status(BackendOptions::from_env())) {
          py::dict d;
          d["name"] = s.name;
          d["description"] = s.description;
          d["builtin"] = s.builtin;
          d["available"] = s.available;
          d["location"] = s.location;
          d["reason"] = s.reason;
          py::list devices;
          for (const auto& dev : s.devices) devices.append(device_dict(dev));
          d["devices"] = devices;
          out.append(d);
        }
        return out;
      },
      "Every backend crbm knows, as `crbm backends --json` lists them: name, description, builtin, "
      "available, "
      "location, reason (why it is not available) and devices.");
  m.def(
      "info",
      [](const py::object& backend) {
        const BackendRef b = resolve_backend(backend);
        py::dict d;
        d["version"] = CRBM_VERSION_STRING;
        d["backend"] = b->backend->name();
        d["device"] = device_dict(b->backend->device());
        return d;
      },
      py::arg("backend") = py::none(),
      "The version, and the backend and device that `backend` (default CRBM_BACKEND) selects, as "
      "`crbm info --json` prints them.");

  // ---- motion ----
  py::class_<Joint>(m, "Joint", "One joint of a skeleton.")
      .def_readonly("name", &Joint::name, "End Sites are named after their parent + \"_End\".")
      .def_readonly("parent", &Joint::parent, "Index of the parent joint, -1 for the root.")
      .def_property_readonly(
          "offset",
          [](const Joint& j) { return py::make_tuple(j.offset[0], j.offset[1], j.offset[2]); },
          "(x, y, z) from the parent, in the skeleton's units.")
      .def_property_readonly(
          "channels",
          [](const Joint& j) {
            std::vector<std::string> out;
            for (Channel c : j.channels) out.push_back(channel_name(c));
            return out;
          },
          "Channel names in file order, e.g. [\"Zrotation\", \"Xrotation\", \"Yrotation\"].")
      .def_readonly("end_site", &Joint::end_site, "An End Site (no channels).")
      .def_readonly("first_channel", &Joint::first_channel,
                    "Column of the joint's first channel in a frame.")
      .def("__repr__", [](const Joint& j) { return "<crbm.Joint " + j.name + ">"; });

  py::class_<Skeleton>(m, "Skeleton", "A BVH hierarchy: joints in file order (parents first).")
      .def_readonly("joints", &Skeleton::joints, "Every joint, End Sites included, parents first.")
      .def_readonly("channel_count", &Skeleton::channel_count, "Values per frame.")
      .def("find", &Skeleton::find, py::arg("name"), "The index of the joint called `name`, or -1.")
      .def_property_readonly("joint_count", &Skeleton::joint_count,
                             "Joints that are not End Sites.")
      .def(
          "channel_names",
          [](const Skeleton& s) {
            std::vector<std::string> out;
            for (const auto& j : s.joints) {
              for (Channel c : j.channels) out.push_back(j.name + "." + channel_name(c));
            }
            return out;
          },
          "\"Joint.Channel\" for every column of a frame.")
      .def("__repr__", [](const Skeleton& s) {
        return "<crbm.Skeleton " + std::to_string(s.joint_count()) + " joints, " +
               std::to_string(s.channel_count) + " channels>";
      });

  py::class_<Motion>(
      m, "Motion",
      "A BVH clip: a skeleton and frames x channels values (degrees and the skeleton's units).")
      .def(py::init([](const Skeleton& skeleton, const py::object& values, double frame_time) {
             if (!(frame_time > 0) || !std::isfinite(frame_time))
               throw py::value_error("frame_time must be > 0 seconds");
             const auto a = matrix<DoubleArray>(values, "values", skeleton.channel_count);
             Motion mo;
             mo.skeleton = skeleton;
             mo.frame_time = frame_time;
             mo.frames = a.shape(0);
             mo.values = to_vector<double>(a);
             return mo;
           }),
           py::arg("skeleton"), py::arg("values"), py::arg("frame_time") = 1.0 / 30,
           "A clip from a skeleton and a (frames, skeleton.channel_count) array.")
      .def_readonly("skeleton", &Motion::skeleton, "The hierarchy.")
      .def_readwrite("frame_time", &Motion::frame_time, "Seconds per frame.")
      .def_property_readonly("fps", &Motion::fps, "Frames per second.")
      .def_readonly("frames", &Motion::frames, "Number of frames.")
      .def_property(
          "values",
          [](const Motion& mo) {
            return to_array(mo.values, mo.frames, mo.skeleton.channel_count);
          },
          [](Motion& mo, const py::object& values) {
            const auto a = matrix<DoubleArray>(values, "values", mo.skeleton.channel_count);
            mo.frames = a.shape(0);
            mo.values = to_vector<double>(a);
          },
          "The frames as a (frames, channels) float64 array (a copy; assign an array to change "
          "them).")
      .def(
          "world_positions",
          [](const Motion& mo) {
            std::vector<double> p;
            {
              py::gil_scoped_release nogil;
              p = world_positions(mo);
            }
            const auto joints = static_cast<py::ssize_t>(mo.skeleton.joints.size());
            py::array_t<double> out({static_cast<py::ssize_t>(mo.frames), joints, py::ssize_t{3}});
            std::copy(p.begin(), p.end(), out.mutable_data());
            return out;
          },
          "Every joint's world position (End Sites included, in skeleton.joints order) at every "
          "frame: a (frames, joints, 3) float64 array in the skeleton's units.")
      .def("__len__", [](const Motion& mo) { return mo.frames; })
      .def("__repr__", [](const Motion& mo) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "<crbm.Motion %ld frames at %.4g fps, %d channels>",
                      long(mo.frames), mo.fps(), mo.skeleton.channel_count);
        return std::string(buf);
      });

  m.def(
      "read_bvh",
      [](const Path& path) {
        need_file(path);
        py::gil_scoped_release nogil;
        return read_bvh(path.string());
      },
      py::arg("path"),
      "Reads a BVH file. FileNotFoundError for a missing one, FormatError with file and line for a "
      "damaged one.");
  m.def("parse_bvh", &parse_bvh, py::arg("text"), py::arg("source") = "<string>",
        "Parses BVH text (`source` names it in errors).");
  m.def(
      "write_bvh",
      [](const Path& path, const Motion& mo, int precision) {
        py::gil_scoped_release nogil;
        write_bvh(path.string(), mo, precision);
      },
      py::arg("path"), py::arg("motion"), py::arg("precision") = 9,
      "Writes a BVH file atomically (all or nothing).");
  m.def("format_bvh", &format_bvh, py::arg("motion"), py::arg("precision") = 9,
        "The clip as BVH text.");

  py::class_<FeaturePipeline>(m, "FeaturePipeline",
                              "The features the models learn (docs/motion.md): exponential maps, a "
                              "body-centred root, constant dimensions "
                              "dropped, z-scored; and the exact way back.")
      .def_property_readonly("skeleton", &FeaturePipeline::skeleton,
                             "The skeleton its clips are on.")
      .def_property_readonly("downsample", &FeaturePipeline::downsample_factor,
                             "Every k-th frame of a take is kept.")
      .def_property_readonly("dim", &FeaturePipeline::dim, "Feature dimensions per frame.")
      .def_property_readonly(
          "root_children",
          [](const FeaturePipeline& p) {
            return std::string(p.children_in_heading_frame() ? "heading" : "local");
          },
          "Where the body root's children's rotations are measured: \"local\" (relative to the "
          "body root) or \"heading\" (in the heading frame).")
      .def_property_readonly(
          "feature_scale",
          [](const FeaturePipeline& p) { return feature_scale_name(p.feature_scale()); },
          "How the features are scaled: \"unit\" (z-scores) or \"kinematic\" (z-scores weighted "
          "by how far each moves the body's joints).")
      .def_property_readonly(
          "root_velocity",
          [](const FeaturePipeline& p) { return root_velocity_name(p.root_velocity()); },
          "What the root's ground velocity features measure: \"root\" (the body root's move) or "
          "\"foot\" (the lowest foot joint's; the root follows from the pose).")
      .def_property_readonly(
          "names",
          [](const FeaturePipeline& p) {
            std::vector<std::string> out;
            for (int k : p.kept()) out.push_back(p.raw_names()[static_cast<std::size_t>(k)]);
            return out;
          },
          "The name of every feature (\"Hips.forward\", \"LeftArm.ex\", ...).")
      .def(
          "to_features",
          [](const FeaturePipeline& p, const Motion& mo) {
            std::vector<float> f;
            {
              py::gil_scoped_release nogil;
              f = p.normalize(p.raw_features(mo));
            }
            return to_array(f, static_cast<std::int64_t>(f.size()) / p.dim(), p.dim());
          },
          py::arg("motion"),
          "A clip on this skeleton as (frames, dim) float32 normalised features (after "
          "downsampling).")
      .def(
          "origin",
          [](const FeaturePipeline& p, const Motion& mo) {
            RootOrigin o;
            p.raw_features(mo, &o);
            return py::make_tuple(o.heading, o.x, o.z);
          },
          py::arg("motion"), "Where the clip's root starts: (heading in radians about +Y, x, z).")
      .def(
          "from_features",
          [](const FeaturePipeline& p, const py::object& features, const py::object& origin,
             double frame_time) {
            const auto a = matrix<FloatArray>(features, "features", p.dim());
            if (!(frame_time > 0)) throw py::value_error("frame_time must be > 0 seconds");
            RootOrigin o;
            if (!origin.is_none()) {
              const auto t = origin.cast<std::tuple<double, double, double>>();
              o = {std::get<0>(t), std::get<1>(t), std::get<2>(t)};
            }
            MotionStream stream(p, frame_time, o);
            stream.push_frames(to_vector<float>(a));
            return stream.motion();
          },
          py::arg("features"), py::arg("origin") = py::none(), py::arg("frame_time") = 1.0 / 30,
          "(frames, dim) normalised features back to a clip whose root starts at origin (heading, "
          "x, z).");

  py::class_<TrainingData>(m, "Dataset",
                           "Training, validation or test data: normalised sequences with one-hot "
                           "style labels, and for BVH takes the "
                           "takes and their feature pipeline.")
      .def_readonly("is_motion", &TrainingData::motion,
                    "BVH takes (with a pipeline) rather than feature files.")
      .def_readonly("styles", &TrainingData::styles,
                    "Style names (label i); empty when unlabelled.")
      .def_property_readonly("sequence_styles", &TrainingData::sequence_styles,
                             "The style of every sequence.")
      .def_property_readonly(
          "sequences",
          [](const TrainingData& d) {
            py::list out;
            for (const auto& s : d.sequences) out.append(to_array(s.frames, s.rows, s.dim));
            return out;
          },
          "The normalised features of every sequence, each a (frames, dim) float32 array.")
      .def(
          "blends",
          [](const TrainingData& d) {
            std::vector<HostSequence> blends;
            {
              py::gil_scoped_release nogil;
              blends = d.blends();
            }
            py::list out;
            for (const auto& s : blends)
              out.append(py::make_tuple(s.name, to_array(s.frames, s.rows, s.dim),
                                        to_array(s.labels, s.rows, s.label_dim)));
            return out;
          },
          "The blends of two styles' takes that train(blend_takes=True) adds (docs/motion.md): "
          "per pair of styles (name, (frames, dim) float32 features, (frames, styles) labels).")
      .def_property_readonly(
          "dim",
          [](const TrainingData& d) { return d.sequences.empty() ? 0 : d.sequences.front().dim; },
          "Feature dimensions per frame.")
      .def_property_readonly(
          "takes",
          [](const TrainingData& d) {
            std::vector<std::string> out;
            for (const auto& t : d.dataset.takes) out.push_back(t.name);
            return out;
          },
          "The file name of every take (BVH data).")
      .def_property_readonly(
          "motions",
          [](const TrainingData& d) {
            std::vector<Motion> out;
            for (const auto& t : d.dataset.takes) out.push_back(t.motion);
            return out;
          },
          "The takes as read (BVH data).")
      .def_property_readonly(
          "pipeline",
          [](const TrainingData& d) -> py::object {
            return d.motion ? py::cast(d.dataset.pipeline) : py::none();
          },
          "The feature pipeline (None for feature files).")
      .def("__len__", [](const TrainingData& d) { return d.sequences.size(); })
      .def("__repr__", [](const TrainingData& d) {
        return "<crbm.Dataset " + std::to_string(d.sequences.size()) + " sequences, " +
               std::to_string(d.styles.size()) + " styles" + (d.motion ? ", BVH>" : ", features>");
      });

  m.def(
      "load_data",
      [](const std::vector<Path>& paths, const std::string& labels,
         const std::string& label_pattern, const std::map<std::string, std::string>& styles,
         const std::string& variable, double fps, const py::object& like,
         const std::string& root_children, double smooth_data, const std::string& feature_scale,
         const std::string& root_velocity) {
        for (const auto& p : paths) need_file(p);
        DataSource s;
        s.paths = strings(paths);
        s.given = styles;
        // The keywords by the library's names (set_data_setting), which parses and checks them.
        const std::pair<const char*, py::object> settings[] = {
            {"labels_csv", py::cast(labels)},           {"label_pattern", py::cast(label_pattern)},
            {"variable", py::cast(variable)},           {"fps", py::cast(fps)},
            {"root_children", py::cast(root_children)}, {"smooth_data", py::cast(smooth_data)},
            {"feature_scale", py::cast(feature_scale)}, {"root_velocity", py::cast(root_velocity)}};
        for (const auto& [name, value] : settings)
          set_data_setting(s, name, setting_text(name, value));
        const FeaturePipeline* pipeline = nullptr;
        if (!like.is_none()) {
          if (py::isinstance<PyModel>(like)) {
            pipeline = &pipeline_of(*like.cast<ModelRef>());
          } else if (py::isinstance<TrainingData>(like)) {
            const TrainingData& d = like.cast<const TrainingData&>();
            if (!d.motion) throw py::value_error("like= must be BVH data or a model trained on it");
            pipeline = &d.dataset.pipeline;
          } else {
            throw py::type_error("like= must be a crbm.Model or a crbm.Dataset");
          }
        }
        py::gil_scoped_release nogil;
        return load_training_data(s, pipeline, "train_data");
      },
      py::arg("paths"), py::kw_only(), py::arg("labels") = "", py::arg("label_pattern") = "",
      py::arg("styles") = std::map<std::string, std::string>{}, py::arg("variable") = "",
      py::arg("fps") = 0.0, py::arg("like") = py::none(), py::arg("root_children") = "local",
      py::arg("smooth_data") = 0.0, py::arg("feature_scale") = "unit",
      py::arg("root_velocity") = "root",
      "Loads BVH files and folders (labelled by a labels.csv beside them, `labels`, "
      "`label_pattern` or `styles` {file name: style}) or .mat / .csv feature files, as "
      "`crbm train --data` does. like=: map BVH takes through a model's (or dataset's) pipeline "
      "instead of fitting one (for validation and test data). root_children=\"heading\": the "
      "body root's children's rotations in the heading frame (`crbm train --root-children`). "
      "smooth_data=: each take low-passed over time first, a Gaussian of this sigma in seconds "
      "(`crbm train --smooth-data`). feature_scale=\"kinematic\": each feature weighted by how "
      "far it moves the body (`crbm train --feature-scale`). root_velocity=\"foot\": the root's "
      "ground velocity measured at the lowest foot joint (`crbm train --root-velocity`).");
  m.def(
      "dataset",
      [](const std::vector<Motion>& motions, const std::vector<std::string>& styles,
         const std::vector<std::string>& names, int downsample, const std::string& feature_scale,
         const std::string& root_velocity) {
        if (motions.empty()) throw py::value_error("dataset needs at least one motion");
        const FeatureScale scale = parse_feature_scale(feature_scale);
        const RootVelocity velocity = parse_root_velocity(root_velocity);
        if (!styles.empty() && styles.size() != motions.size())
          throw py::value_error("styles needs one name per motion");
        if (!names.empty() && names.size() != motions.size())
          throw py::value_error("names needs one name per motion");
        std::vector<std::string> style_names;
        for (const auto& s : styles) {
          if (std::find(style_names.begin(), style_names.end(), s) == style_names.end())
            style_names.push_back(s);
        }
        std::sort(style_names.begin(), style_names.end());
        std::vector<Take> takes;
        for (std::size_t i = 0; i < motions.size(); ++i) {
          Take t;
          t.name = names.empty() ? "motion_" + std::to_string(i + 1) : names[i];
          t.path = t.name;
          t.motion = motions[i];
          if (!styles.empty()) t.style = style_index(style_names, styles[i]);
          takes.push_back(std::move(t));
        }
        return TrainingData::from_dataset(
            make_motion_dataset(std::move(takes), style_names, downsample, false, scale, velocity));
      },
      py::arg("motions"), py::arg("styles") = std::vector<std::string>{}, py::kw_only(),
      py::arg("names") = std::vector<std::string>{}, py::arg("downsample") = 1,
      py::arg("feature_scale") = "unit", py::arg("root_velocity") = "root",
      "A dataset from clips in memory, with a pipeline fitted on them: styles[i] names motion i's "
      "style (styles sorted by name become the labels); feature_scale and root_velocity as "
      "load_data's.");
  m.def(
      "synthetic_gaits",
      [](int per_style, std::int64_t frames, std::uint64_t seed) {
        return TrainingData::from_dataset(synthetic_gait_dataset(per_style, frames, seed));
      },
      py::arg("per_style") = 3, py::arg("frames") = 400, py::arg("seed") = 1,
      "The built-in synthetic gaits (`crbm demo`'s data): per_style takes of every style.");

  m.def(
      "measure",
      [](const Motion& mo) {
        MotionMeasures r;
        {
          py::gil_scoped_release nogil;
          r = measure_motion(mo);
        }
        py::dict d;
        d["frames"] = r.frames;
        d["seconds"] = r.seconds;
        d["finite"] = r.finite;
        if (!r.finite) return d;
        const auto& joints = mo.skeleton.joints;
        d["body_root"] = joints[static_cast<std::size_t>(r.body_root)].name;
        d["standing_height"] = r.standing_height;
        d["root_speed"] = r.root_speed;
        d["stride_frequency"] = r.stride_frequency;
        d["foot_skate"] = r.foot_skate;
        d["planted_speed"] = r.planted_speed;
        d["planted_fraction"] = r.planted_fraction;
        d["level_drift"] = r.level_drift;
        d["jerk"] = r.jerk;
        std::vector<std::string> feet;
        std::vector<double> height, weight;
        for (std::size_t i = 0; i < r.feet.size(); ++i) {
          feet.push_back(joints[static_cast<std::size_t>(r.feet[i])].name);
          for (double h : r.foot_height[i]) {
            height.push_back(h);
            weight.push_back(contact_weight(h, r.contact_height));
          }
        }
        const auto n = static_cast<std::int64_t>(r.feet.size());
        d["feet"] = feet;
        d["foot_height"] = to_array(height, n, r.frames);
        d["contact_weight"] = to_array(weight, n, r.frames);
        return d;
      },
      py::arg("motion"),
      "The clip's measures of docs/evaluation.md (body root, standing height, root speed, "
      "strides, foot skate, planted speed and share, level drift, jerk), and per foot (joint names "
      "in `feet`) "
      "and frame its height above its own lowest level and its contact weight w, as "
      "(feet, frames) arrays.");
  m.def(
      "smooth",
      [](const Motion& mo, double sigma) {
        py::gil_scoped_release nogil;
        return smooth_motion(mo, sigma);
      },
      py::arg("motion"), py::arg("sigma") = 0.033,
      "The clip low-passed over time (docs/motion.md): a Gaussian of `sigma` seconds on every "
      "feature, then back to a clip, as `crbm data smooth` does.");
  m.def(
      "clean_feet",
      [](const Motion& mo, const std::vector<std::string>& ankles, double contact_height,
         double contact_speed, double max_slide, double contact_blend) {
        FootCleanupOptions o;
        o.ankles = ankles;
        o.height_fraction = contact_height;
        o.speed_fraction = contact_speed;
        o.max_slide = max_slide;
        o.blend = contact_blend;
        FootCleanupReport report;
        Motion out;
        {
          py::gil_scoped_release nogil;
          out = clean_feet(mo, o, &report);
        }
        return py::make_tuple(out, json_value(foot_cleanup_json(out, report)));
      },
      py::arg("motion"), py::kw_only(), py::arg("ankles") = std::vector<std::string>{},
      py::arg("contact_height") = FootCleanupOptions{}.height_fraction,
      py::arg("contact_speed") = FootCleanupOptions{}.speed_fraction,
      py::arg("max_slide") = FootCleanupOptions{}.max_slide,
      py::arg("contact_blend") = FootCleanupOptions{}.blend,
      "The foot clean-up (docs/motion.md): the clip with its planted feet pinned by a two-joint "
      "leg IK, and the "
      "report `crbm data clean-feet --json` prints. Returns (motion, report).");

  m.def(
      "write_viewer",
      [](const Path& path, const py::list& clips, const std::string& title) {
        std::vector<ViewerClip> out;
        for (const auto& item : clips) {
          const py::tuple t = py::reinterpret_borrow<py::object>(item).cast<py::tuple>();
          if (t.size() != 2 && t.size() != 4)
            throw py::value_error("each clip is (name, motion) or (name, motion, styles, labels)");
          ViewerClip c{t[0].cast<std::string>(), t[1].cast<Motion>(), {}, {}};
          if (t.size() == 4) {
            c.styles = t[2].cast<std::vector<std::string>>();
            if (!t[3].is_none()) {
              const auto a =
                  matrix<FloatArray>(t[3], "labels", static_cast<std::int64_t>(c.styles.size()));
              c.labels = to_vector<float>(a);
            }
          }
          out.push_back(std::move(c));
        }
        py::gil_scoped_release nogil;
        write_viewer(path.string(), out, title);
      },
      py::arg("path"), py::arg("clips"), py::arg("title") = "crbm",
      "A self-contained HTML page that plays the clips: each (name, motion) or (name, motion, "
      "styles, labels) with "
      "labels a (frames, len(styles)) array of style weights.");

  m.def(
      "evaluate",
      [](const std::vector<Path>& generated, const std::vector<Path>& reference,
         const std::vector<Path>& classifier, const std::map<std::string, std::string>& styles,
         const std::string& labels, const std::string& label_pattern,
         const std::string& reference_labels, const std::string& reference_pattern,
         const std::vector<std::string>& feet, double target_speed, double target_skate,
         double target_strides, double target_level_drift, const std::optional<Path>& html) {
        MotionFiles f;
        f.generated = strings(generated);
        f.reference = strings(reference);
        f.classifier = strings(classifier);
        f.given = styles;
        f.labels_csv = labels;
        f.pattern = label_pattern;
        f.reference_labels = reference_labels;
        f.reference_pattern = reference_pattern;
        MotionQualityOptions q;
        q.feet = feet;
        MotionTargets t{target_speed, target_skate, target_strides, target_level_drift};
        check_targets(t);
        std::string json;
        {
          py::gil_scoped_release nogil;
          const MotionEvaluation e = evaluate_motion_files(f, q);
          if (html)
            write_file_atomically(html->string(),
                                  quality_page_html(e.report, e.generated, e.reference, q));
          json = quality_report_json(e.report, t);
        }
        return json_value(json);
      },
      py::arg("generated"), py::arg("reference"), py::kw_only(),
      py::arg("classifier") = std::vector<Path>{},
      py::arg("styles") = std::map<std::string, std::string>{}, py::arg("labels") = "",
      py::arg("label_pattern") = "", py::arg("reference_labels") = "",
      py::arg("reference_pattern") = "", py::arg("feet") = std::vector<std::string>{},
      py::arg("target_speed") = MotionTargets{}.speed,
      py::arg("target_skate") = MotionTargets{}.skate,
      py::arg("target_strides") = MotionTargets{}.strides,
      py::arg("target_level_drift") = MotionTargets{}.level_drift, py::arg("html") = py::none(),
      "Measures generated BVH files against real takes per style (speed, strides, foot skate, "
      "steps, jerk, freezes, "
      "style recognition, blends, transitions) and returns what `crbm evaluate --json` prints.");

  // ---- models ----
  m.attr("model_types") = model_types();
  py::class_<PyModel, ModelRef>(
      m, "Model",
      "A model of any type (crbm, style-crbm, gated-crbm, factored-crbm, fcrbm, cdbn) with what "
      "generation needs: "
      "the feature pipeline, style names and seed histories. The same files as the command line.")
      .def(py::init([](const std::string& type, std::int64_t visible, std::int64_t labels,
                       const std::vector<std::string>& styles, const py::object& backend,
                       const py::dict& hyper, const py::kwargs& kwargs) {
             Hyperparameters h = hyperparameters(hyper);
             for (const auto& [k, v] : hyperparameters(kwargs)) h[k] = v;
             h["visible"] = std::to_string(visible);
             if (!styles.empty() && labels == 0) labels = static_cast<std::int64_t>(styles.size());
             if (labels > 0) h["labels"] = std::to_string(labels);
             if (!styles.empty() && static_cast<std::int64_t>(styles.size()) != labels) {
               throw py::value_error("styles needs one name per label");
             }
             const BackendRef b = resolve_backend(backend);
             ModelBundle bundle;
             on_device(*b, [&] {
               static_cast<ModelStack&>(bundle) = make_model(*b->backend, type, h);
               return 0;
             });
             bundle.styles = styles;
             return wrap(b, std::move(bundle));
           }),
           py::arg("type"), py::kw_only(), py::arg("visible"), py::arg("labels") = 0,
           py::arg("styles") = std::vector<std::string>{}, py::arg("backend") = py::none(),
           py::arg("hyperparameters") = py::dict(),
           "A fresh model with the type's defaults (those of `crbm train`), changed by keywords "
           "(hidden=, order=, "
           "factors=, style_features=, sharing=, init_scale=, linear_autoregression=, ...) or "
           "hyperparameters= "
           "(e.g. {\"layer1.hidden\": 100} for a cdbn).")
      .def_property_readonly(
          "type", [](const PyModel& mo) { return mo.b().type; }, "One of crbm.model_types.")
      .def_property_readonly(
          "backend", [](const PyModel& mo) { return mo.backend; }, "The crbm.Backend it lives on.")
      .def_property_readonly(
          "hyperparameters",
          [](const PyModel& mo) {
            if (mo.b().model) return mo.b().model->hyperparameters();
            std::map<std::string, std::string> out;  // a cdbn: every layer's, as "layer<i>.<key>"
            const auto layers = mo.b().layers();
            out["layers"] = std::to_string(layers.size());
            for (std::size_t i = 0; i < layers.size(); ++i) {
              for (const auto& [k, v] : layers[i]->hyperparameters())
                out["layer" + std::to_string(i + 1) + "." + k] = v;
            }
            return out;
          },
          "Hyperparameters as text by name, as model files store them (\"layer<i>.<key>\" for a "
          "cdbn).")
      .def_property_readonly(
          "styles", [](const PyModel& mo) { return mo.b().styles; }, "Style names (label i).")
      .def_property_readonly(
          "frame_dim", [](const PyModel& mo) { return mo.b().frame_dim(); },
          "Feature dimensions of a frame.")
      .def_property_readonly(
          "label_dim", [](const PyModel& mo) { return mo.b().label_dim(); },
          "Label inputs (0 for unlabelled types).")
      .def_property_readonly(
          "history_frames", [](const PyModel& mo) { return mo.b().history_frames(); },
          "Frames of history generation needs.")
      .def_property_readonly(
          "frame_time", [](const PyModel& mo) { return mo.b().frame_time(); },
          "Seconds per generated frame.")
      .def_property_readonly(
          "pipeline",
          [](const PyModel& mo) -> py::object {
            return mo.b().has_pipeline ? py::cast(mo.b().pipeline) : py::none();
          },
          "The feature pipeline (None for a model trained on feature files).")
      .def_property_readonly(
          "info", [](const PyModel& mo) { return mo.b().info; },
          "Free-form facts (data, epochs, validation curve, ...).")
      .def_property_readonly(
          "seeds",
          [](const PyModel& mo) {
            py::dict out;
            const std::int64_t n = mo.b().history_frames(), d = mo.b().frame_dim();
            for (const auto& [style, h] : mo.b().seeds) out[py::str(style)] = to_array(h, n, d);
            return out;
          },
          "The seed history of every style, (history_frames, frame_dim) normalised features.")
      .def(
          "parameters",
          [](const PyModel& mo) {
            SafetensorsFile f =
                on_device(*mo.backend, [&] { return bundle_to_safetensors(mo.b()); });
            py::dict out;
            for (const auto& t : f.tensors) {
              if (t.name.rfind("seed.", 0) == 0 || t.name.rfind("ar.", 0) == 0) continue;
              out[py::str(t.name)] = to_array(t.data, t.rows, t.cols);
            }
            return out;
          },
          "Every parameter as a float32 array by the name model files give it (\"W\", \"Av\", "
          "\"layer1.W\", ...).")
      .def(
          "save",
          [](const PyModel& mo, const Path& path) {
            on_device(*mo.backend, [&] {
              save_model_file(path.string(), mo.b());
              return 0;
            });
          },
          py::arg("path"), "Writes the model file atomically (the CLI opens it).")
      .def(
          "labels",
          [](const PyModel& mo, std::int64_t frames, const py::object& style,
             const py::object& blend, const py::object& transition, int crossfade,
             const py::object& labels) {
            const LabelSchedule s =
                schedule_of(mo.b(), style, blend, transition, crossfade, labels);
            return to_array(s.rows(0, frames), frames, mo.b().label_dim());
          },
          py::arg("frames"), py::kw_only(), py::arg("style") = py::none(),
          py::arg("blend") = py::none(), py::arg("transition") = py::none(),
          py::arg("crossfade") = 30, py::arg("labels") = py::none(),
          "The label values generate() would use for these keywords, as a (frames, label_dim) "
          "array.")
      .def(
          "generate_features",
          [](const ModelRef& mo, std::int64_t frames, const py::object& style,
             const py::object& blend, const py::object& transition, int crossfade,
             const py::object& labels, std::int64_t streams, std::uint64_t seed,
             const py::object& gibbs, const py::object& init_noise, const py::object& init) {
            if (frames < 1) throw py::value_error("frames must be >= 1");
            if (streams < 1) throw py::value_error("streams must be >= 1");
            ModelBundle& b = mo->b();
            const SamplerConfig sc = sampler_config(b, seed, gibbs, init_noise);
            const LabelSchedule schedule =
                schedule_of(b, style, blend, transition, crossfade, labels);
            const Start start = start_of(b, init);
            const auto out = on_device(*mo->backend, [&] {
              return start_generator(b, streams, sc, schedule, start).generate(frames);
            });
            py::array_t<float> a({static_cast<py::ssize_t>(streams),
                                  static_cast<py::ssize_t>(frames),
                                  static_cast<py::ssize_t>(b.frame_dim())});
            float* p = a.mutable_data();
            for (const auto& s : out) p = std::copy(s.begin(), s.end(), p);
            return a;
          },
          py::arg("frames"), py::kw_only(), py::arg("style") = py::none(),
          py::arg("blend") = py::none(), py::arg("transition") = py::none(),
          py::arg("crossfade") = 30, py::arg("labels") = py::none(), py::arg("streams") = 1,
          py::arg("seed") = 1, py::arg("gibbs") = py::none(), py::arg("init_noise") = py::none(),
          py::arg("init") = py::none(),
          "Generated normalised features, a (streams, frames, frame_dim) float32 array (see "
          "generate()).")
      .def(
          "generate",
          [](const ModelRef& mo, std::int64_t frames, const py::object& style,
             const py::object& blend, const py::object& transition, int crossfade,
             const py::object& labels, const py::object& streams_arg, std::uint64_t seed,
             const py::object& gibbs, const py::object& init_noise, const py::object& init,
             bool prepend, bool clean) -> py::object {
            if (frames < 1) throw py::value_error("frames must be >= 1");
            const std::int64_t streams =
                streams_arg.is_none() ? 1 : streams_arg.cast<std::int64_t>();
            if (streams < 1) throw py::value_error("streams must be >= 1");
            ModelBundle& b = mo->b();
            pipeline_of(*mo);
            if (prepend && init.is_none())
              throw py::value_error("prepend needs init= (the clip to put first)");
            const SamplerConfig sc = sampler_config(b, seed, gibbs, init_noise);
            const LabelSchedule schedule =
                schedule_of(b, style, blend, transition, crossfade, labels);
            const Start start = start_of(b, init);
            if (prepend && !start.continues)
              throw py::value_error(
                  "prepend needs init= a clip (a Motion or a BVH path), not features");
            if (clean) cleanup_legs(b.pipeline.skeleton());  // the legs exist, before generating
            const auto motions = on_device(*mo->backend, [&] {
              const auto features =
                  start_generator(b, streams, sc, schedule, start).generate(frames);
              std::vector<Motion> out;
              for (const auto& f : features) {
                MotionStream stream = b.motion_stream(start.continuation.origin,
                                                      prepend ? &start.continuation.clip : nullptr);
                stream.push_frames(f);
                out.push_back(clean ? clean_feet(stream.motion()) : stream.motion());
              }
              return out;
            });
            if (streams_arg.is_none()) return py::cast(motions.front());
            return py::cast(motions);
          },
          py::arg("frames"), py::kw_only(), py::arg("style") = py::none(),
          py::arg("blend") = py::none(), py::arg("transition") = py::none(),
          py::arg("crossfade") = 30, py::arg("labels") = py::none(),
          py::arg("streams") = py::none(), py::arg("seed") = 1, py::arg("gibbs") = py::none(),
          py::arg("init_noise") = py::none(), py::arg("init") = py::none(),
          py::arg("prepend") = false, py::arg("clean_feet") = false,
          "Generates motion as `crbm generate` does: style= (a name), blend= ({name: weight}), "
          "transition= ([(name, "
          "frame), ...] with crossfade= frames), or labels= (raw label values); streams=N "
          "independent streams "
          "(a list of N clips; without it one clip); init= a clip (Motion or BVH path) to "
          "continue, or a "
          "(history_frames, frame_dim) array of normalised features; prepend= puts the init clip "
          "first; "
          "clean_feet= runs the foot clean-up on each clip. The same seed gives the CLI's numbers.")
      .def(
          "stream",
          [](const ModelRef& mo, std::uint64_t seed, const py::object& gibbs,
             const py::object& init_noise, const py::object& init, const py::object& style,
             std::int64_t keep) {
            if (keep < 0) throw py::value_error("keep must be >= 0");
            ModelBundle& b = mo->b();
            auto s = std::make_unique<PyStream>();
            s->model = mo;
            const SamplerConfig sc = sampler_config(b, seed, gibbs, init_noise);
            const Start start = start_of(b, init);
            const LabelSchedule schedule =
                schedule_of(b, style, py::none(), py::none(), 0, py::none());
            on_device(*mo->backend, [&] {
              s->generator =
                  std::make_unique<Generator>(start_generator(b, 1, sc, schedule, start));
              return 0;
            });
            if (b.has_pipeline) {
              s->motion =
                  std::make_unique<MotionStream>(b.motion_stream(start.continuation.origin));
              s->motion->keep_last(keep);
            }
            return s;
          },
          py::arg("seed") = 1, py::kw_only(), py::arg("gibbs") = py::none(),
          py::arg("init_noise") = py::none(), py::arg("init") = py::none(),
          py::arg("style") = py::none(), py::arg("keep") = 0,
          "One stream for real-time use: Stream.step(labels) returns the next frame. "
          "Stream.motion keeps every frame, or only the last `keep` (>= 1), so that memory "
          "stays flat in a stream that runs for hours.")
      .def(
          "predict",
          [](const ModelRef& mo, const py::object& data, const py::object& gibbs, int chains,
             const py::object& ar_data) {
            PredictionOptions o;
            o.gibbs_steps = gibbs.is_none() ? -1 : gibbs.cast<int>();
            o.chains = chains;
            if (chains < 1) throw py::value_error("chains must be >= 1");
            const TrainingData& d = data_of(data);
            const TrainingData* ar = ar_data.is_none() ? nullptr : &data_of(ar_data);
            const std::string json = on_device(*mo->backend, [&] {
              return prediction_report_json(predict_data(mo->b(), d, o, ar));
            });
            return json_value(json);
          },
          py::arg("data"), py::kw_only(), py::arg("gibbs") = py::none(), py::arg("chains") = 10,
          py::arg("ar_data") = py::none(),
          "One-step prediction of data (load it with like=model) beside the previous-frame and "
          "AR(n) baselines: what "
          "`crbm predict --json` prints. ar_data= fits the AR(n) baseline on that data (e.g. the "
          "training data).")
      .def("__repr__", [](const PyModel& mo) {
        return "<crbm.Model " + mo.b().type + ", " + std::to_string(mo.b().frame_dim()) +
               " dims, " + std::to_string(mo.b().styles.size()) + " styles, on " +
               mo.backend->backend->name() + ">";
      });

  m.def(
      "load",
      [](const Path& path, const py::object& backend) {
        need_file(path);
        const BackendRef b = resolve_backend(backend);
        return wrap(b, on_device(*b, [&] { return load_model_file(*b->backend, path.string()); }));
      },
      py::arg("path"), py::arg("backend") = py::none(),
      "Opens a model file (written by `crbm train` or Model.save).");

  py::class_<PyStream>(m, "Stream", "Frame-by-frame generation from one model (Model.stream()).")
      .def(
          "step",
          [](PyStream& s, const py::object& labels) -> py::object {
            ModelBundle& b = s.model->b();
            if (!labels.is_none()) {
              LabelSchedule schedule;
              if (py::isinstance<py::str>(labels))
                schedule = schedule_of(b, labels, py::none(), py::none(), 0, py::none());
              else if (py::isinstance<py::dict>(labels))
                schedule = schedule_of(b, py::none(), labels, py::none(), 0, py::none());
              else
                schedule = schedule_of(b, py::none(), py::none(), py::none(), 0, labels);
              s.generator->set_schedule(schedule);
            }
            std::vector<double> channels;
            on_device(*s.model->backend, [&] {
              s.generator->step();
              s.features = b.layers().front()->backend().download(s.generator->frame());
              if (s.motion) channels = s.motion->push(s.features.data());
              return 0;
            });
            if (!s.motion) return to_array(s.features, 1, b.frame_dim()).attr("reshape")(-1);
            return to_array(channels, 1, static_cast<std::int64_t>(channels.size()))
                .attr("reshape")(-1);
          },
          py::arg("labels") = py::none(),
          "Generates the next frame: labels a style name, a {name: weight} blend or raw label "
          "values (None: as before). "
          "Returns the frame's BVH channel values (float64), or its features for a model without a "
          "skeleton.")
      .def_property_readonly(
          "features",
          [](const PyStream& s) {
            return to_array(s.features, 1, static_cast<std::int64_t>(s.features.size()))
                .attr("reshape")(-1);
          },
          "The last frame's normalised features.")
      .def_property_readonly(
          "frames", [](const PyStream& s) { return s.generator->frames(); },
          "Frames generated so far.")
      .def_property_readonly(
          "motion",
          [](const PyStream& s) -> py::object {
            return s.motion ? py::cast(s.motion->motion()) : py::none();
          },
          "Every frame so far as a clip (None without a skeleton).");

  // ---- training ----
  py::class_<PyTraining>(m, "_Training")
      .def(py::init([](const py::object& data, const std::string& type, const std::string& preset,
                       const py::object& backend, const py::dict& config, const py::dict& run,
                       const py::dict& hyper) {
             const TrainingData& d = data_of(data);
             TrainingRunOptions o;
             if (preset == "quick") {
               if (type != "fcrbm") throw py::value_error("the quick preset is an fcrbm");
               o = TrainingRunOptions::quick_fcrbm();
             } else if (preset.empty()) {
               o = TrainingRunOptions::for_model(type);
             } else {
               throw py::value_error("preset must be \"quick\" or none, not '" + preset + "'");
             }
             for (const auto& [k, v] : hyperparameters(hyper)) o.hyperparameters[k] = v;
             // The settings by the library's names (set_training_setting); None: the default.
             for (const py::dict* settings : {&config, &run}) {
               for (const auto& [key, value] : *settings) {
                 const std::string k = py::str(key);
                 if (value.is_none() || k == "validation") continue;
                 set_training_setting(o, k, setting_text(k, value));
               }
             }
             const py::object validation = run["validation"];
             if (!validation.is_none()) o.validation = &data_of(validation);
             auto t = std::make_unique<PyTraining>();
             t->backend = resolve_backend(backend);
             t->checkpoint = o.checkpoint;
             try {
               t->run = on_device(*t->backend, [&] {
                 return std::make_unique<TrainingRun>(*t->backend->backend, d, o);
               });
             } catch (const UnknownHyperparameter& e) {
               // A misspelt training keyword lands among the hyperparameters: name both.
               throw InvalidArgument(std::string(e.what()) + "; crbm.train's own keywords: " +
                                     join_list(training_setting_names(false)) +
                                     ", validation, backend, preset, hyperparameters, callback, "
                                     "progress");
             }
             return t;
           }),
           py::arg("data"), py::arg("type"), py::arg("preset"), py::arg("backend"),
           py::arg("config"), py::arg("run"), py::arg("hyperparameters"))
      .def("train_epoch",
           [](PyTraining& t) {
             TrainingRun& r = t.r();
             return epoch_dict(on_device(*t.backend, [&] { return r.train_epoch(); }));
           })
      .def_property_readonly("finished", [](PyTraining& t) { return t.r().finished(); })
      .def_property_readonly("epoch", [](PyTraining& t) { return t.r().epoch(); })
      .def_property_readonly("epochs", [](PyTraining& t) { return t.r().epochs(); })
      .def_property_readonly("type", [](PyTraining& t) { return t.r().options().type; })
      .def_property_readonly("checkpoint", [](PyTraining& t) { return t.checkpoint; })
      .def(
          "save_checkpoint",
          [](PyTraining& t, const Path& path) {
            TrainingRun& r = t.r();
            on_device(*t.backend, [&] {
              r.save_checkpoint(path.string());
              return 0;
            });
          },
          py::arg("path"))
      .def("finish", [](PyTraining& t) {
        TrainingRun& r = t.r();
        ModelBundle b = on_device(*t.backend, [&] { return r.finish(); });
        t.run.reset();
        return wrap(t.backend, std::move(b));
      });
}
