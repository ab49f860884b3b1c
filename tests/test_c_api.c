/* The C API from C: backend, model file, streaming generation with styles and labels, the foot
 * clean-up, training, errors.
 * Usage: test_c_api MODEL CLIP.bvh DATA  (a model with styles, e.g. from `crbm train`; a clip on
 * its skeleton; a folder of labelled BVH takes to train on; CRBM_BACKEND picks the backend).
 * Prints "N passed, M failed". */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "crbm/crbm.h"

static int passed = 0, failed = 0;

/* Training's callback: counts the epochs; stops (non-zero) at epoch `stop_at` when it is set. */
struct epochs_seen {
  int count, last_epoch, planned, stop_at, finite;
};
static int on_epoch(int epoch, int epochs, double reconstruction_error, void* user) {
  struct epochs_seen* seen = (struct epochs_seen*)user;
  ++seen->count;
  seen->last_epoch = epoch;
  seen->planned = epochs;
  seen->finite = seen->finite && isfinite(reconstruction_error);
  return seen->stop_at > 0 && epoch >= seen->stop_at;
}

static int file_exists(const char* path) {
  FILE* f = fopen(path, "rb");
  if (f) fclose(f);
  return f != NULL;
}

/* Whether two files hold the same bytes. */
static int same_bytes(const char* a, const char* b) {
  FILE* fa = fopen(a, "rb");
  FILE* fb = fopen(b, "rb");
  int same = fa != NULL && fb != NULL;
  while (same) {
    const int ca = fgetc(fa), cb = fgetc(fb);
    if (ca != cb) same = 0;
    if (ca == EOF || cb == EOF) break;
  }
  if (fa) fclose(fa);
  if (fb) fclose(fb);
  return same;
}
#define CHECK(cond)                                                                     \
  do {                                                                                  \
    if (cond) {                                                                         \
      ++passed;                                                                         \
    } else {                                                                            \
      ++failed;                                                                         \
      printf("%s:%d: FAILED: %s (%s)\n", __FILE__, __LINE__, #cond, crbm_last_error()); \
    }                                                                                   \
  } while (0)

int main(int argc, char** argv) {
  if (argc != 4) {
    printf(
        "usage: test_c_api MODEL CLIP.bvh DATA (a clip on the model's skeleton, to continue; a "
        "folder of labelled BVH takes, to train on)\n");
    return 2;
  }
  crbm_backend* be = NULL;
  CHECK(crbm_backend_from_env(&be) == CRBM_OK);
  if (!be) {
    printf("0 passed, 1 failed\n");
    return 1;
  }
  printf("backend %s\n", crbm_backend_name(be));
  crbm_backend* bogus = NULL;
  CHECK(crbm_backend_create("bogus", &bogus) == CRBM_ERROR_BACKEND_LOAD);
  CHECK(strstr(crbm_last_error(), "valid choices") != NULL);
  CHECK(bogus == NULL);
  CHECK(crbm_backend_create(NULL, &bogus) == CRBM_ERROR_INVALID_ARGUMENT);

  crbm_model* missing = NULL;
  CHECK(crbm_model_load(be, "/nonexistent/model.crbm", &missing) == CRBM_ERROR_INVALID_ARGUMENT);
  CHECK(strlen(crbm_last_error()) > 0);

  crbm_model* model = NULL;
  CHECK(crbm_model_load(be, argv[1], &model) == CRBM_OK);
  if (!model) {
    printf("%d passed, %d failed\n", passed, failed + 1);
    return 1;
  }
  const size_t dim = crbm_model_feature_dim(model), labels = crbm_model_label_count(model);
  const size_t channels = crbm_model_channel_count(model);
  CHECK(dim > 0);
  CHECK(labels > 0);
  CHECK(channels > 0);
  CHECK(crbm_model_style(model, 0) != NULL);
  CHECK(crbm_model_style(model, labels) == NULL);

  crbm_generator* gen = NULL;
  CHECK(crbm_generator_create(model, 7, &gen) == CRBM_OK);
  float features[512];
  double frame[1024];
  CHECK(dim <= 512 && channels <= 1024);
  CHECK(crbm_generator_read_features(gen, features, dim) ==
        CRBM_ERROR_INVALID_ARGUMENT); /* no frame yet */
  CHECK(crbm_generator_set_style(gen, crbm_model_style(model, 1)) == CRBM_OK);
  CHECK(crbm_generator_set_style(gen, "no-such-style") == CRBM_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(crbm_last_error(), crbm_model_style(model, 0)) != NULL); /* lists the valid ones */
  int finite = 1;
  double first_root = 0, last_root = 0;
  for (int t = 0; t < 40; ++t) {
    if (t == 20) {
      float blend[64] = {0};
      blend[0] = 0.5f;
      blend[labels - 1] = 0.5f;
      CHECK(crbm_generator_set_labels(gen, blend, labels) == CRBM_OK);
    }
    CHECK(crbm_generator_step(gen) == CRBM_OK);
    CHECK(crbm_generator_read_channels(gen, frame, channels) == CRBM_OK);
    for (size_t c = 0; c < channels; ++c) finite = finite && isfinite(frame[c]);
    if (t == 0) first_root = frame[2];
    last_root = frame[2];
  }
  CHECK(finite);
  CHECK(crbm_generator_read_features(gen, features, dim) == CRBM_OK);
  CHECK(crbm_generator_read_features(gen, features, dim + 1) == CRBM_ERROR_INVALID_ARGUMENT);
  CHECK(crbm_generator_set_labels(gen, features, labels + 3) == CRBM_ERROR_INVALID_ARGUMENT);
  printf("root moved from %.2f to %.2f\n", first_root, last_root);
  CHECK(fabs(last_root - first_root) > 1e-3); /* the trajectory is integrated */
  CHECK(crbm_generator_step(NULL) == CRBM_ERROR_INVALID_ARGUMENT);
  CHECK(crbm_generator_continue_bvh(gen, argv[2]) ==
        CRBM_ERROR_INVALID_ARGUMENT); /* after a step */
  crbm_generator_free(gen);
  /* Continuing a clip: its end is where the root goes on from. */
  {
    crbm_generator* cont = NULL;
    CHECK(crbm_generator_create(model, 7, &cont) == CRBM_OK);
    CHECK(crbm_generator_continue_bvh(cont, "/nonexistent/clip.bvh") != CRBM_OK);
    CHECK(crbm_generator_continue_bvh(cont, argv[2]) == CRBM_OK);
    CHECK(crbm_generator_step(cont) == CRBM_OK);
    CHECK(crbm_generator_read_channels(cont, frame, channels) == CRBM_OK);
    printf("continued %s: first root x %.2f, z %.2f\n", argv[2], frame[0], frame[2]);
    CHECK(fabs(frame[0]) + fabs(frame[2]) > 1.0); /* not restarted at the origin */
    crbm_generator_free(cont);
  }
  /* The foot clean-up of a clip, file to file; a bad ankle name writes nothing. */
  {
    char cleaned[4096], never[4096];
    /* Written beside the model, not beside the clip: other tests read the clip's folder as
     * training takes, and a stray BVH file there has no style label. */
    snprintf(cleaned, sizeof cleaned, "%s.clean-%s.bvh", argv[1], crbm_backend_name(be));
    snprintf(never, sizeof never, "%s.never-%s.bvh", argv[1], crbm_backend_name(be));
    remove(never);
    CHECK(crbm_clean_feet_bvh(argv[2], cleaned, NULL) == CRBM_OK);
    FILE* f = fopen(cleaned, "r");
    CHECK(f != NULL);
    if (f) fclose(f);
    remove(cleaned);
    CHECK(crbm_clean_feet_bvh(argv[2], cleaned, "LeftFoot,RightFoot") == CRBM_OK);
    remove(cleaned);
    CHECK(crbm_clean_feet_bvh(argv[2], never, "Tail") == CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(crbm_last_error(), "'Tail' is not a joint") != NULL);
    f = fopen(never, "r");
    CHECK(f == NULL);
    if (f) fclose(f);
    CHECK(crbm_clean_feet_bvh(NULL, cleaned, NULL) == CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(crbm_clean_feet_bvh("/nonexistent/clip.bvh", never, NULL) == CRBM_ERROR_INVALID_ARGUMENT);
  }
  /* Training a small FCRBM on the labelled takes, with settings by name, then generating from
   * it; the same seed gives the same file; bad settings and a stop write nothing. */
  {
    const char* data[1] = {argv[3]};
    char trained[4096], again[4096], never[4096];
    snprintf(trained, sizeof trained, "%s.c-train-%s.crbm", argv[1], crbm_backend_name(be));
    snprintf(again, sizeof again, "%s.c-train-again-%s.crbm", argv[1], crbm_backend_name(be));
    snprintf(never, sizeof never, "%s.c-train-never-%s.crbm", argv[1], crbm_backend_name(be));
    remove(never);
    const char* settings =
        "epochs=3 hidden=20 order=3 factors=10 style_features=5 cd_steps=2 batch_size=50\n"
        "past_noise=0.45 average_epochs=2 seed=4 feature_scale=kinematic init_scale=0.1";
    struct epochs_seen seen = {0, 0, 0, 0, 1};
    CHECK(crbm_train(be, "fcrbm", data, 1, settings, trained, on_epoch, &seen) == CRBM_OK);
    CHECK(seen.count == 3 && seen.last_epoch == 3 && seen.planned == 3 && seen.finite);
    CHECK(crbm_train(be, NULL, data, 1, settings, again, NULL, NULL) == CRBM_OK); /* fcrbm */
    CHECK(same_bytes(trained, again));
    crbm_model* fresh = NULL;
    CHECK(crbm_model_load(be, trained, &fresh) == CRBM_OK);
    if (fresh) {
      CHECK(crbm_model_label_count(fresh) == crbm_model_label_count(model));
      crbm_generator* g = NULL;
      CHECK(crbm_generator_create(fresh, 1, &g) == CRBM_OK);
      CHECK(crbm_generator_set_style(g, crbm_model_style(fresh, 1)) == CRBM_OK);
      const size_t fresh_channels = crbm_model_channel_count(fresh);
      int ok = fresh_channels == channels;
      for (int t = 0; ok && t < 10; ++t) {
        ok = crbm_generator_step(g) == CRBM_OK &&
             crbm_generator_read_channels(g, frame, fresh_channels) == CRBM_OK;
        for (size_t c = 0; ok && c < fresh_channels; ++c) ok = isfinite(frame[c]);
      }
      CHECK(ok);
      crbm_generator_free(g);
      crbm_model_free(fresh);
    }
    /* A quoted value, and another seed: another model. */
    CHECK(crbm_train(be, "fcrbm", data, 1,
                     "epochs=3 hidden=20 order=3 factors=10 style_features=5 cd_steps=2 "
                     "batch_size=50 seed=5 chain_start=\"data\"",
                     again, NULL, NULL) == CRBM_OK);
    CHECK(!same_bytes(trained, again));
    remove(trained);
    remove(again);
    /* Errors: each names what is wrong, and nothing is written. */
    CHECK(crbm_train(be, "fcrbm", data, 1, "epochs=x", never, NULL, NULL) ==
          CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(crbm_last_error(), "training setting 'epochs': 'x' is not an integer") != NULL);
    CHECK(crbm_train(be, "fcrbm", data, 1, "epoch=3", never, NULL, NULL) ==
          CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(crbm_last_error(), "hyperparameter 'epoch' is not one of") != NULL);
    CHECK(strstr(crbm_last_error(), "the training settings are: ") != NULL);
    CHECK(crbm_train(be, "fcrbm", data, 1, "epochs", never, NULL, NULL) ==
          CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(crbm_last_error(), "'epochs' is not name=value") != NULL);
    CHECK(crbm_train(be, "fcrbm", data, 1, "label_pattern=\"(\\w+)", never, NULL, NULL) ==
          CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(crbm_last_error(), "no closing quote") != NULL);
    CHECK(crbm_train(be, "fcrbm", data, 1, "epochs=2 average_epochs=3", never, NULL, NULL) ==
          CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(crbm_last_error(), "average epochs must be in [0, epochs = 2], got 3") != NULL);
    CHECK(crbm_train(be, "rbm3", data, 1, NULL, never, NULL, NULL) == CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(crbm_train(be, "fcrbm", data, 0, NULL, never, NULL, NULL) == CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(crbm_train(be, "fcrbm", NULL, 1, NULL, never, NULL, NULL) == CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(crbm_train(be, "fcrbm", data, 1, NULL, NULL, NULL, NULL) == CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(crbm_train(NULL, "fcrbm", data, 1, NULL, never, NULL, NULL) ==
          CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(crbm_train(be, "fcrbm", data, 1, "epochs=1", "/nonexistent/folder/m.crbm", NULL, NULL) ==
          CRBM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(crbm_last_error(), "folder '/nonexistent/folder' does not exist") != NULL);
    const char* missing[1] = {"/nonexistent/takes"};
    CHECK(crbm_train(be, "fcrbm", missing, 1, "epochs=1", never, NULL, NULL) != CRBM_OK);
    struct epochs_seen stop = {0, 0, 0, 2, 1};
    CHECK(crbm_train(be, "fcrbm", data, 1, settings, never, on_epoch, &stop) ==
          CRBM_ERROR_CANCELLED);
    CHECK(stop.count == 2);
    CHECK(!file_exists(never));
  }
  crbm_model_free(model);
  crbm_backend_free(be);
  crbm_generator_free(NULL);
  crbm_model_free(NULL);
  crbm_backend_free(NULL);
  printf("%d passed, %d failed\n", passed, failed);
  return failed ? 1 : 0;
}
