// The C API (include/crbm/crbm.h): exceptions become status codes and a per-thread message.
#include "crbm/crbm.h"

#include <algorithm>
#include <memory>
#include <new>
#include <string>

#include "crbm/error.hpp"
#include "crbm/generation.hpp"
#include "crbm/model_file.hpp"
#include "crbm/registry.hpp"

struct crbm_backend {
  std::unique_ptr<crbm::Backend> backend;
};
struct crbm_model {
  crbm::ModelBundle bundle;
};
struct crbm_generator {
  crbm_model* model;
  std::unique_ptr<crbm::Sampler> sampler;
  crbm::Tensor labels, frame;
  std::vector<float> features;  // the last frame, downloaded on demand
  bool have_features = false;
  crbm::RootOrigin origin;      // where the root of frame `origin_frame` stands
  std::int64_t origin_frame = 1;
  std::vector<double> last_raw; // raw features of the last frame whose channels were read
  std::int64_t frames = 0;
};

namespace {

thread_local std::string g_last_error;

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
    *out = new crbm_backend{crbm::create_backend(name)};
  });
}

crbm_status crbm_backend_from_opencl(void* context, void* device, void* queue, crbm_backend** out) {
  return guard([&] {
    need(out, "out");
    using Create = crbm::Backend* (*)(void*, void*, void*);
    auto* table = crbm::Registry::instance().get_proc_address("opencl", "crbm_opencl_interop");
    if (!table) throw crbm::BackendLoadError("the OpenCL plugin has no interop table");
    // The first member of the interop table creates a backend from host handles.
    const Create create = *reinterpret_cast<const Create*>(table);
    *out = new crbm_backend{std::unique_ptr<crbm::Backend>(create(context, device, queue))};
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
  return model && model->bundle.has_pipeline ? static_cast<size_t>(model->bundle.pipeline.skeleton().channel_count) : 0;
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
    g->sampler = std::make_unique<crbm::Sampler>(b.layers(), 1, sc);
    std::vector<float> history;
    if (!b.seeds.empty()) {
      history = b.styles.empty() || !b.seeds.count(b.styles[0]) ? b.seeds.begin()->second : b.seeds.at(b.styles[0]);
    } else {
      history.assign(static_cast<std::size_t>(b.history_frames() * b.frame_dim()), 0.0f);
    }
    g->sampler->set_history(history);
    crbm::Backend& be = b.layers().front()->backend();
    if (b.label_dim() > 0) {
      g->labels = be.alloc(1, b.label_dim());
      std::vector<float> first(static_cast<std::size_t>(b.label_dim()), 0.0f);
      first[0] = 1.0f;
      be.upload(g->labels, first.data(), first.size());
    }
    g->frame = be.alloc(1, b.frame_dim());
    *out = g.release();
  });
}

void crbm_generator_free(crbm_generator* generator) { delete generator; }

crbm_status crbm_generator_set_labels(crbm_generator* g, const float* labels, size_t count) {
  return guard([&] {
    need(g, "generator");
    need(labels, "labels");
    if (g->labels.empty()) throw crbm::InvalidArgument("this model takes no labels");
    if (count != static_cast<size_t>(g->labels.size())) {
      throw crbm::InvalidArgument("need " + std::to_string(g->labels.size()) + " label values, got " + std::to_string(count));
    }
    g->model->bundle.layers().front()->backend().upload(g->labels, labels, count);
  });
}

crbm_status crbm_generator_set_style(crbm_generator* g, const char* style) {
  return guard([&] {
    need(g, "generator");
    need(style, "style");
    const auto& styles = g->model->bundle.styles;
    std::vector<float> row(static_cast<std::size_t>(g->labels.size()), 0.0f);
    for (std::size_t i = 0; i < styles.size(); ++i) {
      if (styles[i] == style) {
        row[i] = 1.0f;
        g->model->bundle.layers().front()->backend().upload(g->labels, row.data(), row.size());
        return;
      }
    }
    std::string valid;
    for (const auto& s : styles) valid += (valid.empty() ? "" : ", ") + s;
    throw crbm::InvalidArgument(std::string("unknown style '") + style + "'; the model's styles are: " + valid);
  });
}

crbm_status crbm_generator_step(crbm_generator* g) {
  return guard([&] {
    need(g, "generator");
    g->sampler->step(g->labels, g->frame);
    g->have_features = false;
    ++g->frames;
  });
}

crbm_status crbm_generator_read_features(crbm_generator* g, float* out, size_t count) {
  return guard([&] {
    need(g, "generator");
    need(out, "out");
    if (g->frames == 0) throw crbm::InvalidArgument("no frame yet: call crbm_generator_step first");
    if (count != static_cast<size_t>(g->frame.size())) {
      throw crbm::InvalidArgument("need room for " + std::to_string(g->frame.size()) + " features, got " + std::to_string(count));
    }
    if (!g->have_features) {
      g->features = g->model->bundle.layers().front()->backend().download(g->frame);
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
    if (!b.has_pipeline) throw crbm::InvalidArgument("this model has no skeleton (it was trained on feature files)");
    if (count != static_cast<size_t>(b.pipeline.skeleton().channel_count)) {
      throw crbm::InvalidArgument("need room for " + std::to_string(b.pipeline.skeleton().channel_count) + " channels");
    }
    std::vector<float> f(static_cast<std::size_t>(g->frame.size()));
    const crbm_status s = crbm_generator_read_features(g, f.data(), f.size());
    if (s != CRBM_OK) throw crbm::Error(g_last_error);
    // The root moves on by the velocity of the previously read frame (read every frame to keep
    // the whole trajectory).
    if (g->frames > g->origin_frame && !g->last_raw.empty()) {
      g->origin = b.pipeline.advance(g->origin, g->last_raw.data());
      g->origin_frame = g->frames;
    }
    g->last_raw = b.pipeline.denormalize(f);
    const crbm::Motion m = b.pipeline.to_motion(g->last_raw, 1, g->origin, 1.0 / 30);
    std::copy(m.values.begin(), m.values.end(), out);
  });
}

}  // extern "C"
