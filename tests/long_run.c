/* Long runs through the C API (docs/reliability.md): streaming generation for many frames, with
 * resident memory sampled after warm-up, every frame checked for NaN or Inf, and the motion
 * checked for health: no divergence (every joint angle but the root's within 1e4 degrees)
 * and no freezing (no second, 30 frames, in which every joint rotation moves less than 1e-3
 * degrees per frame).
 *
 *   long_run MODEL single FRAMES            one generator
 *   long_run MODEL many GENERATORS FRAMES   that many generators in one process, in turn
 *   long_run MODEL threads THREADS FRAMES   that many host threads, each with its own backend,
 *                                           model and generator
 * The backend is CRBM_BACKEND's. Prints the figures; exits 1 on a failed check. */
#include <crbm/crbm.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define CHECK(call)                                                 \
  do {                                                              \
    if ((call) != CRBM_OK) {                                        \
      fprintf(stderr, "%s failed: %s\n", #call, crbm_last_error()); \
      return 0;                                                     \
    }                                                               \
  } while (0)

static double now_seconds(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Resident set size in MiB (/proc/self/statm). */
static double rss_mib(void) {
  FILE* f = fopen("/proc/self/statm", "r");
  long pages = 0, resident = 0;
  if (!f) return 0;
  if (fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
  fclose(f);
  return (double)resident * (double)sysconf(_SC_PAGESIZE) / (1024.0 * 1024.0);
}

/* One stream's health so far. */
typedef struct {
  crbm_generator* generator;
  double* previous;
  double* frame;
  size_t channels;
  long still_frames, longest_still;
  long nonfinite, beyond; /* frames with a NaN or Inf, or a joint angle beyond 1e4 degrees */
  double largest;         /* the largest |joint angle| */
} stream;

static int stream_open(stream* s, crbm_model* model, uint64_t seed, size_t style) {
  memset(s, 0, sizeof *s);
  s->channels = crbm_model_channel_count(model);
  if (s->channels == 0) {
    fprintf(stderr, "the model has no skeleton\n");
    return 0;
  }
  s->previous = calloc(s->channels, sizeof(double));
  s->frame = calloc(s->channels, sizeof(double));
  CHECK(crbm_generator_create(model, seed, &s->generator));
  const char* name = crbm_model_style(
      model, style % (crbm_model_label_count(model) ? crbm_model_label_count(model) : 1));
  if (name) CHECK(crbm_generator_set_style(s->generator, name));
  return 1;
}

/* One frame: generate, read, check. Rotation channels are those after the root's six. */
static int stream_step(stream* s, long t) {
  CHECK(crbm_generator_step(s->generator));
  CHECK(crbm_generator_read_channels(s->generator, s->frame, s->channels));
  double moved = 0;
  int nonfinite = 0, beyond = 0;
  for (size_t c = 0; c < s->channels; ++c) {
    const double v = s->frame[c];
    if (!isfinite(v)) nonfinite = 1;
    /* The root's six channels (its position and heading) travel without bound as the figure
       walks and turns; every other channel is a joint's angle, continuous over time. */
    if (c < 6) continue;
    if (fabs(v) > s->largest) s->largest = fabs(v);
    if (fabs(v) > 1e4) beyond = 1;
    moved = fmax(moved, fabs(v - s->previous[c]));
  }
  s->nonfinite += nonfinite;
  s->beyond += beyond;
  if (t > 0 && moved < 1e-3) {
    if (++s->still_frames > s->longest_still) s->longest_still = s->still_frames;
  } else {
    s->still_frames = 0;
  }
  memcpy(s->previous, s->frame, s->channels * sizeof(double));
  return 1;
}

static void stream_close(stream* s) {
  crbm_generator_free(s->generator);
  free(s->previous);
  free(s->frame);
}

typedef struct {
  const char* path;
  long generators, frames;
  uint64_t seed;
  /* results */
  int ok;
  double seconds, rss_warm, rss_end, rss_max;
  long longest_still, nonfinite, beyond;
  double largest;
} job;

/* `generators` streams of `frames` frames each, in turn, on one backend and model. */
static void* run_job(void* arg) {
  job* j = arg;
  j->ok = 0;
  crbm_backend* backend = NULL;
  crbm_model* model = NULL;
  if (crbm_backend_from_env(&backend) != CRBM_OK ||
      crbm_model_load(backend, j->path, &model) != CRBM_OK) {
    fprintf(stderr, "setup failed: %s\n", crbm_last_error());
    crbm_backend_free(backend);
    return NULL;
  }
  stream* streams = calloc((size_t)j->generators, sizeof(stream));
  int ok = 1;
  for (long g = 0; g < j->generators && ok; ++g)
    ok = stream_open(&streams[g], model, j->seed + (uint64_t)g, (size_t)g);
  const long warm = j->frames / 20 > 0 ? j->frames / 20 : 1;
  const double start = now_seconds();
  for (long t = 0; t < j->frames && ok; ++t) {
    for (long g = 0; g < j->generators && ok; ++g) ok = stream_step(&streams[g], t);
    if (t + 1 == warm) j->rss_warm = rss_mib();
    if (t + 1 >= warm && (t + 1) % warm == 0) {
      const double r = rss_mib();
      if (r > j->rss_max) j->rss_max = r;
    }
  }
  j->seconds = now_seconds() - start;
  j->rss_end = rss_mib();
  for (long g = 0; g < j->generators; ++g) {
    if (streams[g].longest_still > j->longest_still) j->longest_still = streams[g].longest_still;
    j->nonfinite += streams[g].nonfinite;
    j->beyond += streams[g].beyond;
    if (streams[g].largest > j->largest) j->largest = streams[g].largest;
    if (streams[g].generator) stream_close(&streams[g]);
  }
  free(streams);
  crbm_model_free(model);
  crbm_backend_free(backend);
  j->ok = ok;
  return NULL;
}

int main(int argc, char** argv) {
  if (argc < 4) {
    fprintf(
        stderr,
        "usage: long_run MODEL single FRAMES | many GENERATORS FRAMES | threads THREADS FRAMES\n");
    return 2;
  }
  const char* mode = argv[2];
  const int single = strcmp(mode, "single") == 0;
  if (!single && argc < 5) {
    fprintf(stderr, "long_run: %s needs a count and FRAMES\n", mode);
    return 2;
  }
  const long count = single ? 1 : atol(argv[3]);
  const long frames = atol(argv[single ? 3 : 4]);
  if (count < 1 || frames < 20 || (!single && strcmp(mode, "many") && strcmp(mode, "threads"))) {
    fprintf(stderr, "long_run: bad arguments\n");
    return 2;
  }
  const int threads = strcmp(mode, "threads") == 0;
  const long jobs = threads ? count : 1;
  job* all = calloc((size_t)jobs, sizeof(job));
  pthread_t* ids = calloc((size_t)jobs, sizeof(pthread_t));
  for (long i = 0; i < jobs; ++i) {
    all[i].path = argv[1];
    all[i].generators = threads ? 1 : count;
    all[i].frames = frames;
    all[i].seed = 1 + (uint64_t)i * 1000;
  }
  if (threads) {
    for (long i = 0; i < jobs; ++i) pthread_create(&ids[i], NULL, run_job, &all[i]);
    for (long i = 0; i < jobs; ++i) pthread_join(ids[i], NULL);
  } else {
    run_job(&all[0]);
  }
  int failed = 0, call_failed = 0;
  long longest = 0, nonfinite = 0, beyond = 0;
  double seconds = 0, largest = 0;
  for (long i = 0; i < jobs; ++i) {
    call_failed |= !all[i].ok;
    nonfinite += all[i].nonfinite;
    beyond += all[i].beyond;
    if (all[i].largest > largest) largest = all[i].largest;
    if (all[i].longest_still > longest) longest = all[i].longest_still;
    if (all[i].seconds > seconds) seconds = all[i].seconds;
  }
  failed = call_failed || nonfinite || beyond;
  /* Memory: after warm-up the resident set may grow by at most 4 MiB plus 2% (allocator noise). */
  const double warm = all[0].rss_warm,
               peak = all[0].rss_max > all[0].rss_end ? all[0].rss_max : all[0].rss_end;
  const int grew = !threads && peak > warm * 1.02 + 4.0;
  const long streams = threads ? jobs : count;
  printf(
      "%s: %ld stream(s) x %ld frames in %.1f s (%.0f frames/s); resident %.1f MiB after "
      "warm-up, %.1f MiB at most after; longest still stretch %ld frames; largest joint angle "
      "%.0f degrees; %ld frame(s) with NaN or Inf, %ld beyond 1e4 degrees%s\n",
      mode, streams, frames, seconds, (double)streams * (double)frames / seconds, warm, peak,
      longest, largest, nonfinite, beyond, call_failed ? "; a call failed" : "");
  if (failed) return 1;
  if (grew) {
    printf("resident memory grew after warm-up\n");
    return 1;
  }
  if (longest >= 30) {
    printf("the motion froze (a second with no rotation moving)\n");
    return 1;
  }
  printf("long run OK\n");
  free(all);
  free(ids);
  return 0;
}
