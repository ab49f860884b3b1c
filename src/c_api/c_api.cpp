// The C API (include/crbm/crbm.h): exceptions become status codes and a per-thread message.
#include <algorithm>
#include <memory>
#include <new>
#include <string>

#include "crbm/crbm.h"
#include "crbm/error.hpp"
#include "crbm/files.hpp"
#include "crbm/generation.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/foot_cleanup.hpp"
#include "crbm/motion/motion_stream.hpp"
#include "crbm/registry.hpp"
#include "crbm/text.hpp"
#include "crbm/workflow.hpp"

struct crbm_backend {
  std::unique_ptr<crbm::Backend> backend;
};
struct crbm_model {
  crbm::ModelBundle bundle;
};
struct crbm_generator {
  crbm_model* model;
  std::unique_ptr<crbm::Generator> generator;
  std::vector<float> features;  // the last frame, downloaded on demand
  bool have_features = false;
  // The frames whose channels were read, turned into motion (root path integrated over them).
  std::unique_ptr<crbm::MotionStream> motion;
  std::int64_t channels_frame = 0;  // the frame whose channels were read last (0: none)
  std::vector<double> channels;     // and its values
};

namespace {

thread_local std::string g_last_error;

// A training's callback asked it to stop.
struct Cancelled : std::exception {
  const char* what() const noexcept override {
    return "the callback stopped the training; nothing was written";
  }
};

template <typename Fn>
crbm_status guard(Fn fn) {
  try {
    fn();
    g_last_error.clear();
    return CRBM_OK;
  } catch (const crbm::InvalidArgument& e) {
    g_last_error = e.what();
    return CRBM_ERROR_INVALID_ARGUMENT;
  } catch (const crbm::DeviceError& e) {
    g_last_error = e.what();
    return CRBM_ERROR_DEVICE;
  } catch (const crbm::BuildError& e) {
    g_last_error = e.what();
    return CRBM_ERROR_BUILD;
  } catch (const crbm::BackendLoadError& e) {
    g_last_error = e.what();
    return CRBM_ERROR_BACKEND_LOAD;
  } catch (const crbm::FormatError& e) {
    g_last_error = e.what();
    return CRBM_ERROR_FORMAT;
  } catch (const crbm::TrainingDiverged& e) {
    g_last_error = e.what();
    return CRBM_ERROR_DIVERGED;
  } catch (const Cancelled& e) {
    g_last_error = e.what();
    return CRBM_ERROR_CANCELLED;
  } catch (const std::exception& e) {
    g_last_error = e.what();
    return CRBM_ERROR_INTERNAL;
  } catch (...) {
    g_last_error = "unknown error";
    return CRBM_ERROR_INTERNAL;
  }
}

void need(const void* p, const char* what) {
  if (!p) throw crbm::InvalidArgument(std::string(what) + " is NULL");
}

// "name=value name2=\"a value\" ..." -> (name, value) pairs in order.
std::vector<std::pair<std::string, std::string>> parse_settings(const char* text) {
  std::vector<std::pair<std::string, std::string>> out;
  if (!text) return out;
  const std::string s(text);
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  std::size_t i = 0;
  while (true) {
    while (i < s.size() && space(s[i])) ++i;
    if (i == s.size()) break;
    const std::size_t start = i;
    while (i < s.size() && !space(s[i]) && s[i] != '=') ++i;
    const std::string name = s.substr(start, i - start);
    if (i == s.size() || s[i] != '=' || name.empty()) {
      throw crbm::InvalidArgument("settings: '" + s.substr(start, i - start) +
                                  "' is not name=value");
    }
    ++i;
    std::string value;
    if (i < s.size() && s[i] == '"') {
      const std::size_t close = s.find('"', i + 1);
      if (close == std::string::npos) {
        throw crbm::InvalidArgument("settings: the value of '" + name + "' has no closing quote");
      }
      value = s.substr(i + 1, close - i - 1);
      i = close + 1;
      if (i < s.size() && !space(s[i])) {
        throw crbm::InvalidArgument("settings: a space must follow the quoted value of '" + name +
                                    "'");
      }
    } else {
      const std::size_t begin = i;
      while (i < s.size() && !space(s[i])) ++i;
      value = s.substr(begin, i - begin);
    }
    out.emplace_back(name, value);
  }
  return out;
}

}  // namespace

extern "C" {

const char* crbm_last_error(void) { return g_last_error.c_str(); }

crbm_status crbm_backend_from_env(crbm_backend** out) {
  return guard([&] {
    need(out, "out");
    *out = new crbm_backend{crbm::create_backend_from_env()};
  });
}

crbm_status crbm_backend_create(const char* name, crbm_backend** out) {
  return guard([&] {
    need(out, "out");
    need(name, "name");
    // Like crbm_backend_from_env, the environment sets the backend up (CRBM_OPENCL_DEVICE, ...).
    *out = new crbm_backend{crbm::create_backend(name, crbm::BackendOptions::from_env())};
  });
}

crbm_status crbm_backend_from_opencl(void* context, void* device, void* queue, crbm_backend** out) {
  return guard([&] {
    need(out, "out");
    using Create = crbm::Backend* (*)(void*, void*, void*, const crbm::BackendOptions&);
    const crbm::BackendOptions options = crbm::BackendOptions::from_env();
    auto* proc = crbm::Registry::instance().get_proc_address(
        "opencl", "crbm_opencl_create_from_handles_with", options);
    if (!proc)
      throw crbm::BackendLoadError("the OpenCL plugin cannot create a backend from host handles");
    // Set up by the environment, like every backend the C API makes (the kernel cache, ...).
    const Create create = reinterpret_cast<Create>(proc);
    *out =
        new crbm_backend{std::unique_ptr<crbm::Backend>(create(context, device, queue, options))};
  });
}

const char* crbm_backend_name(const crbm_backend* backend) {
  return backend && backend->backend ? backend->backend->name().c_str() : "";
}

void crbm_backend_free(crbm_backend* backend) { delete backend; }

crbm_status crbm_model_load(crbm_backend* backend, const char* path, crbm_model** out) {
  return guard([&] {
    need(backend, "backend");
    need(path, "path");
    need(out, "out");
    *out = new crbm_model{crbm::load_model_file(*backend->backend, path)};
  });
}

void crbm_model_free(crbm_model* model) { delete model; }

size_t crbm_model_feature_dim(const crbm_model* model) {
  return model ? static_cast<size_t>(const_cast<crbm_model*>(model)->bundle.frame_dim()) : 0;
}

size_t crbm_model_label_count(const crbm_model* model) {
  return model ? static_cast<size_t>(const_cast<crbm_model*>(model)->bundle.label_dim()) : 0;
}

size_t crbm_model_channel_count(const crbm_model* model) {
  return model && model->bundle.has_pipeline
             ? static_cast<size_t>(model->bundle.pipeline.skeleton().channel_count)
             : 0;
}

const char* crbm_model_style(const crbm_model* model, size_t i) {
  return model && i < model->bundle.styles.size() ? model->bundle.styles[i].c_str() : nullptr;
}

crbm_status crbm_generator_create(crbm_model* model, uint64_t seed, crbm_generator** out) {
  return guard([&] {
    need(model, "model");
    need(out, "out");
    auto g = std::make_unique<crbm_generator>();
    g->model = model;
    crbm::ModelBundle& b = model->bundle;
    crbm::SamplerConfig sc = crbm::SamplerConfig::for_model(b.type);
    sc.seed = seed;
    // The first style, from its seed history (crbm::Generator's defaults).
    g->generator = std::make_unique<crbm::Generator>(b.generator(1, sc));
    if (b.has_pipeline) {
      g->motion = std::make_unique<crbm::MotionStream>(b.motion_stream());
      // Frames are read one by one: memory stays flat however long it runs.
      g->motion->keep_last(1);
    }
    *out = g.release();
  });
}

void crbm_generator_free(crbm_generator* generator) { delete generator; }

crbm_status crbm_generator_set_labels(crbm_generator* g, const float* labels, size_t count) {
  return guard([&] {
    need(g, "generator");
    need(labels, "labels");
    const auto need_count = static_cast<size_t>(g->generator->label_dim());
    if (need_count == 0) throw crbm::InvalidArgument("this model takes no labels");
    if (count != need_count) {
      throw crbm::InvalidArgument("need " + std::to_string(need_count) + " label values, got " +
                                  std::to_string(count));
    }
    g->generator->set_schedule(
        crbm::LabelSchedule::values(std::vector<float>(labels, labels + count)));
  });
}

crbm_status crbm_generator_set_style(crbm_generator* g, const char* style) {
  return guard([&] {
    need(g, "generator");
    need(style, "style");
    const int index = crbm::style_index(g->generator->styles(), style);
    g->generator->set_schedule(crbm::LabelSchedule::style(g->generator->label_dim(), index));
  });
}

crbm_status crbm_generator_continue_bvh(crbm_generator* g, const char* path) {
  return guard([&] {
    need(g, "generator");
    need(path, "path");
    if (g->generator->frames() > 0)
      throw crbm::InvalidArgument("continue a clip before the first step");
    const crbm::ModelBundle::Continuation c = g->model->bundle.continuation(crbm::read_bvh(path));
    g->generator->set_history(c.history);
    g->motion = std::make_unique<crbm::MotionStream>(g->model->bundle.motion_stream(c.origin));
    g->motion->keep_last(1);
  });
}

crbm_status crbm_generator_step(crbm_generator* g) {
  return guard([&] {
    need(g, "generator");
    g->generator->step();
    g->have_features = false;
  });
}

crbm_status crbm_generator_read_features(crbm_generator* g, float* out, size_t count) {
  return guard([&] {
    need(g, "generator");
    need(out, "out");
    if (g->generator->frames() == 0)
      throw crbm::InvalidArgument("no frame yet: call crbm_generator_step first");
    const auto dim = static_cast<size_t>(g->generator->frame_dim());
    if (count != dim) {
      throw crbm::InvalidArgument("need room for " + std::to_string(dim) + " features, got " +
                                  std::to_string(count));
    }
    if (!g->have_features) {
      g->features = g->model->bundle.layers().front()->backend().download(g->generator->frame());
      g->have_features = true;
    }
    std::copy(g->features.begin(), g->features.end(), out);
  });
}

crbm_status crbm_generator_read_channels(crbm_generator* g, double* out, size_t count) {
  return guard([&] {
    need(g, "generator");
    need(out, "out");
    crbm::ModelBundle& b = g->model->bundle;
    if (!g->motion)
      throw crbm::InvalidArgument("this model has no skeleton (it was trained on feature files)");
    if (count != static_cast<size_t>(b.pipeline.skeleton().channel_count)) {
      throw crbm::InvalidArgument(
          "need room for " + std::to_string(b.pipeline.skeleton().channel_count) + " channels");
    }
    // Each frame goes into the motion once, when its channels are first read: the root path
    // integrates the frames read (read every frame to keep the whole trajectory).
    if (g->channels_frame != g->generator->frames()) {
      std::vector<float> f(static_cast<std::size_t>(g->generator->frame_dim()));
      const crbm_status s = crbm_generator_read_features(g, f.data(), f.size());
      if (s != CRBM_OK) throw crbm::Error(g_last_error);
      g->channels = g->motion->push(f.data());
      g->channels_frame = g->generator->frames();
    }
    std::copy(g->channels.begin(), g->channels.end(), out);
  });
}

crbm_status crbm_train(crbm_backend* backend, const char* model, const char* const* paths,
                       size_t path_count, const char* settings, const char* output,
                       crbm_epoch_callback callback, void* user) {
  return guard([&] {
    need(backend, "backend");
    need(output, "output");
    if (path_count == 0) throw crbm::InvalidArgument("no training data: path_count is 0");
    need(paths, "paths");
    crbm::DataSource source;
    for (size_t i = 0; i < path_count; ++i) {
      if (!paths[i]) throw crbm::InvalidArgument("paths[" + std::to_string(i) + "] is NULL");
      source.paths.emplace_back(paths[i]);
    }
    const std::string type = model ? model : "fcrbm";
    crbm::TrainingRunOptions options = crbm::TrainingRunOptions::for_model(type);
    for (const auto& [name, value] : parse_settings(settings))
      crbm::set_training_setting(options, name, value, &source);
    options.config.validate();  // before the data is read
    crbm::check_output_file(output);
    const crbm::TrainingData data = crbm::load_training_data(source, nullptr, "train_data");
    std::unique_ptr<crbm::TrainingRun> run;
    try {
      run = std::make_unique<crbm::TrainingRun>(*backend->backend, data, options);
    } catch (const crbm::UnknownHyperparameter& e) {
      throw crbm::InvalidArgument(std::string(e.what()) + "; the training settings are: " +
                                  crbm::join_list(crbm::training_setting_names()));
    }
    run->run([&](const crbm::RunEpoch& e) {
      if (callback &&
          callback(e.report.epoch, e.report.epochs, e.report.reconstruction_error, user) != 0)
        throw Cancelled();
      return true;
    });
    crbm::ModelBundle trained = run->finish();
    crbm::save_model_file(output, trained);
  });
}

crbm_status crbm_clean_feet_bvh(const char* input, const char* output, const char* ankles) {
  return guard([&] {
    need(input, "input");
    need(output, "output");
    crbm::FootCleanupOptions options;
    if (ankles != nullptr) {
      const std::string list(ankles);
      for (std::size_t start = 0; start <= list.size();) {
        const std::size_t comma = std::min(list.find(',', start), list.size());
        if (comma > start) options.ankles.push_back(list.substr(start, comma - start));
        start = comma + 1;
      }
    }
    const crbm::Motion motion = crbm::read_bvh(input);
    crbm::write_bvh(output, crbm::clean_feet(motion, options));
  });
}

}  // extern "C"
