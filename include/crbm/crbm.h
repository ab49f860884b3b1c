/* The C API of crbm: train a model file or load one, and generate motion frame by frame, on the
 * CPU or on an OpenCL device (also a host application's own context). Opaque handles, status codes,
 * and the last error message per thread. Every function is safe to call with any argument: a bad
 * one gives a status, never a crash.
 *
 * Threads: a handle may be used by one thread at a time. Different backends (and the models and
 * generators on them) may be used from different threads at once. */
#ifndef CRBM_CRBM_H
#define CRBM_CRBM_H

#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__)
#define CRBM_C_API __attribute__((visibility("default")))
#else
#define CRBM_C_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

typedef enum crbm_status {
  CRBM_OK = 0,
  CRBM_ERROR_INVALID_ARGUMENT =
      1,                       /* a bad argument, shape, name or option; a path naming no file */
  CRBM_ERROR_DEVICE = 2,       /* an OpenCL call failed */
  CRBM_ERROR_BUILD = 3,        /* a device program failed to compile */
  CRBM_ERROR_BACKEND_LOAD = 4, /* no such backend, plugin missing, no device */
  CRBM_ERROR_FORMAT = 5,       /* a damaged or foreign file */
  CRBM_ERROR_INTERNAL = 6,     /* anything else (out of memory, ...) */
  CRBM_ERROR_CANCELLED = 7,    /* a training's callback asked it to stop; nothing was written */
  CRBM_ERROR_DIVERGED = 8      /* a training diverged past its retries; nothing was written */
} crbm_status;

typedef struct crbm_backend crbm_backend;
typedef struct crbm_model crbm_model;
typedef struct crbm_generator crbm_generator;

/* The message of the last failed call on this thread ("" when none). */
CRBM_C_API const char* crbm_last_error(void);

/* Backends: from CRBM_BACKEND (and CRBM_OPENCL_DEVICE), by name ("cpu", "opencl"), or on a host
 * application's own OpenCL objects (cl_context, cl_device_id, cl_command_queue passed as void*;
 * retained by crbm, released by crbm_backend_free). */
CRBM_C_API crbm_status crbm_backend_from_env(crbm_backend** out);
CRBM_C_API crbm_status crbm_backend_create(const char* name, crbm_backend** out);
CRBM_C_API crbm_status crbm_backend_from_opencl(void* cl_context, void* cl_device_id,
                                                void* cl_command_queue, crbm_backend** out);
/* "cpu" or "opencl"; valid while the backend lives. */
CRBM_C_API const char* crbm_backend_name(const crbm_backend* backend);
CRBM_C_API void crbm_backend_free(crbm_backend* backend);

/* Models: a model file written by `crbm train` (or the library). The backend must outlive it. */
CRBM_C_API crbm_status crbm_model_load(crbm_backend* backend, const char* path, crbm_model** out);
CRBM_C_API void crbm_model_free(crbm_model* model);
/* Feature dimensions of a frame, label inputs, BVH channels per frame (0 without a skeleton). */
CRBM_C_API size_t crbm_model_feature_dim(const crbm_model* model);
CRBM_C_API size_t crbm_model_label_count(const crbm_model* model);
CRBM_C_API size_t crbm_model_channel_count(const crbm_model* model);
/* Style names (label i), or NULL past the end. */
CRBM_C_API const char* crbm_model_style(const crbm_model* model, size_t i);

/* Streaming generation: one stream seeded with the model's stored history, labels set to the
 * first style. The model must outlive the generator. */
CRBM_C_API crbm_status crbm_generator_create(crbm_model* model, uint64_t seed,
                                             crbm_generator** out);
CRBM_C_API void crbm_generator_free(crbm_generator* generator);
/* Labels for the next frames: one style by name, or label_count values (blend weights or
 * real-valued controls). */
CRBM_C_API crbm_status crbm_generator_set_style(crbm_generator* generator, const char* style);
CRBM_C_API crbm_status crbm_generator_set_labels(crbm_generator* generator, const float* labels,
                                                 size_t count);
/* Continues the BVH clip at `path` (on the model's skeleton, at least its history long): its last
 * frames become the history, and the root goes on from where the clip ends, facing its way.
 * Call before the first step. */
CRBM_C_API crbm_status crbm_generator_continue_bvh(crbm_generator* generator, const char* path);
/* Generates the next frame (on the device; labels are uploaded only when they change). */
CRBM_C_API crbm_status crbm_generator_step(crbm_generator* generator);
/* The last frame (one download): normalised features (feature_dim floats), or BVH channel values
 * in the model's skeleton order (channel_count doubles). The root's trajectory is integrated from
 * the origin over the frames whose channels were read: read every frame to keep it whole. */
CRBM_C_API crbm_status crbm_generator_read_features(crbm_generator* generator, float* out,
                                                    size_t count);
CRBM_C_API crbm_status crbm_generator_read_channels(crbm_generator* generator, double* out,
                                                    size_t count);

/* Training, as `crbm train` trains (docs/embedding.md, "Training"): a model of type `model`
 * ("crbm", "fcrbm", "cdbn", ...; NULL: "fcrbm") trained on `path_count` paths, BVH files or
 * folders (labelled by style as `crbm train` labels them: a labels.csv beside them, or the
 * setting label_pattern) or .mat / .csv feature files, and written to the model file `output`
 * (atomically; on an error nothing is written, and an output that cannot be written is
 * reported before any training).
 * `settings`: NULL, or name=value pairs separated by white space (a value in double quotes may
 * hold spaces), with the names of crbm's training settings, data settings and the model's
 * hyperparameters, for example
 *   "epochs=200 past_noise=0.45 average_epochs=20 feature_scale=kinematic seed=3 hidden=600"
 * Settings left out take the model type's reference defaults.
 * `callback`: NULL, or called after every epoch with the epoch, the epochs planned (of the layer,
 * for a cdbn) and the reconstruction error; a non-zero return stops the training
 * (CRBM_ERROR_CANCELLED). Runs on the calling thread, minutes to hours on real takes. */
typedef int (*crbm_epoch_callback)(int epoch, int epochs, double reconstruction_error, void* user);
CRBM_C_API crbm_status crbm_train(crbm_backend* backend, const char* model,
                                  const char* const* paths, size_t path_count, const char* settings,
                                  const char* output, crbm_epoch_callback callback, void* user);

/* The foot clean-up, an optional step after generation (docs/motion.md, "Foot clean-up"): reads
 * the BVH clip at `input`, pins its planted feet with a two-joint leg IK and writes the result to
 * `output` (atomically: on an error nothing is written). `ankles`: the ankle joint of each leg,
 * comma-separated, or NULL for the joints named like Foot or Ankle. It needs the whole clip (a
 * contact's pin depends on its later frames): write the generated frames out first. */
CRBM_C_API crbm_status crbm_clean_feet_bvh(const char* input, const char* output,
                                           const char* ankles);

#ifdef __cplusplus
}
#endif

#endif /* CRBM_CRBM_H */
