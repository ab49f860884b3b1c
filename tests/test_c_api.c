/* The C API from C: backend, model file, streaming generation with styles and labels, errors.
 * Usage: test_c_api MODEL_FILE  (a model with styles, e.g. from `crbm train`; CRBM_BACKEND picks
 * the backend). Prints "N passed, M failed". */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "crbm/crbm.h"

static int passed = 0, failed = 0;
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
  if (argc != 3) {
    printf("usage: test_c_api MODEL CLIP.bvh (a clip on the model's skeleton, to continue)\n");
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
    snprintf(cleaned, sizeof cleaned, "%s.clean-%s.bvh", argv[2], crbm_backend_name(be));
    snprintf(never, sizeof never, "%s.never-%s.bvh", argv[2], crbm_backend_name(be));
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
  crbm_model_free(model);
  crbm_backend_free(be);
  crbm_generator_free(NULL);
  crbm_model_free(NULL);
  crbm_backend_free(NULL);
  printf("%d passed, %d failed\n", passed, failed);
  return failed ? 1 : 0;
}
