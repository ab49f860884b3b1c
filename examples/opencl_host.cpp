// Embedding crbm in a host application that has its own OpenCL context: the host's kernel
// animates style weights (a slider moving between two styles) in a device buffer, crbm
// generates each frame into another device buffer on the host's own queue, and the host's second
// kernel consumes the frame. Nothing crosses to the host inside the loop (crbm's counters say so).
//
//   example_opencl_host [MODEL.crbm] [--frames N]
// Without a model file it trains a small FCRBM on the built-in synthetic gaits first.
#define CL_TARGET_OPENCL_VERSION 120
#define CL_USE_DEPRECATED_OPENCL_1_2_APIS
#include <CL/cl.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "crbm/error.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/generation.hpp"
#include "crbm/instrumentation.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/opencl.hpp"
#include "crbm/training.hpp"

namespace {

const char* const kHostKernels = R"CL(
__kernel void slider(__global float* labels, int count, int frame, int period) {
  const int i = get_global_id(0);
  if (i >= count) return;
  const float a = 0.5f + 0.5f * sin(6.2831853f * (float)frame / (float)period);
  labels[i] = i == 0 ? 1.0f - a : (i == 1 ? a : 0.0f);
}
__kernel void consume(__global const float* frame, int dim, __global float* energy) {
  if (get_global_id(0) != 0) return;
  float s = 0.0f;
  for (int d = 0; d < dim; ++d) s += frame[d] * frame[d];
  energy[0] += s;
}
)CL";

#define CHECK_CL(call)                                         \
  do {                                                         \
    const cl_int status_ = (call);                             \
    if (status_ != CL_SUCCESS) {                               \
      std::fprintf(stderr, "%s failed: %d\n", #call, status_); \
      std::exit(1);                                            \
    }                                                          \
  } while (0)

}  // namespace

int main(int argc, char** argv) {
  std::string model_path;
  int frames = 200;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else
      model_path = argv[i];
  }
  // ---- the host application's own OpenCL objects
  // --------------------------------------------------
  cl_platform_id platform;
  cl_uint platforms = 0;
  if (clGetPlatformIDs(1, &platform, &platforms) != CL_SUCCESS || platforms == 0) {
    std::printf("CRBM_SKIP: no OpenCL platform\n");
    return 0;
  }
  cl_device_id device;
  CHECK_CL(clGetDeviceIDs(platform, CL_DEVICE_TYPE_ALL, 1, &device, nullptr));
  cl_int err;
  cl_context context = clCreateContext(nullptr, 1, &device, nullptr, nullptr, &err);
  CHECK_CL(err);
  cl_command_queue queue = clCreateCommandQueue(context, device, 0, &err);
  CHECK_CL(err);
  const char* source = kHostKernels;
  cl_program program = clCreateProgramWithSource(context, 1, &source, nullptr, &err);
  CHECK_CL(err);
  CHECK_CL(clBuildProgram(program, 1, &device, "", nullptr, nullptr));
  cl_kernel slider = clCreateKernel(program, "slider", &err);
  CHECK_CL(err);
  cl_kernel consume = clCreateKernel(program, "consume", &err);
  CHECK_CL(err);
  int status = 0;
  try {
    // ---- crbm on the host's context and queue
    // ------------------------------------------------------
    const crbm::OpenclInterop& cl = crbm::opencl_interop();
    std::unique_ptr<crbm::Backend> backend(cl.create_from_handles(context, device, queue));
    crbm::Backend& be = *backend;
    crbm::ModelBundle bundle;
    if (!model_path.empty()) {
      bundle = crbm::load_model_file(be, model_path);
    } else {  // a small FCRBM on the synthetic gaits
      const crbm::MotionDataset d = crbm::synthetic_gait_dataset(1, 200, 1);
      crbm::FcrbmConfig c;
      c.visible = d.pipeline.dim();
      c.labels = static_cast<std::int64_t>(d.styles.size());
      c.hidden = 60;
      c.order = 4;
      c.factors = {30, 30, 30};
      c.style_features = 10;
      c.init_scale = 0.1f;
      bundle.type = "fcrbm";
      bundle.model = std::make_unique<crbm::FactoredConditionalRbm>(be, c);
      const crbm::SequenceData data = crbm::upload_sequences(be, d.sequences());
      crbm::TrainingConfig t = crbm::TrainingConfig::fcrbm_release();
      t.epochs = 5;
      t.cd_steps = 2;
      crbm::Trainer(*bundle.model, data, t).run();
    }
    const std::int64_t dim = bundle.frame_dim(), labels = bundle.label_dim();
    if (labels < 2)
      throw crbm::InvalidArgument("the example needs a model with at least two styles");
    // Device buffers the host owns: style weights in, the generated frame out, a result.
    cl_mem label_buf =
        clCreateBuffer(context, CL_MEM_READ_WRITE, sizeof(float) * labels, nullptr, &err);
    CHECK_CL(err);
    cl_mem frame_buf =
        clCreateBuffer(context, CL_MEM_READ_WRITE, sizeof(float) * dim, nullptr, &err);
    CHECK_CL(err);
    const float zero = 0.0f;
    cl_mem energy_buf = clCreateBuffer(context, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR,
                                       sizeof(float), const_cast<float*>(&zero), &err);
    CHECK_CL(err);
    const crbm::Tensor label_t = cl.wrap_buffer(be, label_buf, 0, 1, labels, crbm::DType::kF32);
    const crbm::Tensor frame_t = cl.wrap_buffer(be, frame_buf, 0, 1, dim, crbm::DType::kF32);
    crbm::Sampler sampler(bundle.layers(), 1, crbm::SamplerConfig::for_model(bundle.type));
    sampler.set_history(
        bundle.seeds.empty()
            ? std::vector<float>(static_cast<std::size_t>(bundle.history_frames() * dim), 0.0f)
            : bundle.seeds.begin()->second);
    const cl_int count = static_cast<cl_int>(labels), d = static_cast<cl_int>(dim), period = 100;
    const size_t global = 64, one = 1;
    be.synchronize();
    crbm::reset_counters(be);
    for (cl_int f = 0; f < frames; ++f) {
      CHECK_CL(clSetKernelArg(slider, 0, sizeof(cl_mem), &label_buf));
      CHECK_CL(clSetKernelArg(slider, 1, sizeof(cl_int), &count));
      CHECK_CL(clSetKernelArg(slider, 2, sizeof(cl_int), &f));
      CHECK_CL(clSetKernelArg(slider, 3, sizeof(cl_int), &period));
      CHECK_CL(
          clEnqueueNDRangeKernel(queue, slider, 1, nullptr, &global, nullptr, 0, nullptr, nullptr));
      sampler.step(label_t,
                   frame_t);  // same in-order queue: ordered after the slider, before consume
      CHECK_CL(clSetKernelArg(consume, 0, sizeof(cl_mem), &frame_buf));
      CHECK_CL(clSetKernelArg(consume, 1, sizeof(cl_int), &d));
      CHECK_CL(clSetKernelArg(consume, 2, sizeof(cl_mem), &energy_buf));
      CHECK_CL(
          clEnqueueNDRangeKernel(queue, consume, 1, nullptr, &one, nullptr, 0, nullptr, nullptr));
    }
    const crbm::BackendCounters loop = crbm::counters(be);
    float energy = 0;
    CHECK_CL(clEnqueueReadBuffer(queue, energy_buf, CL_TRUE, 0, sizeof energy, &energy, 0, nullptr,
                                 nullptr));
    std::printf("generated %d frames on %s with the host's context and queue\n", frames,
                be.device().name.c_str());
    std::printf(
        "transfers in the generation loop: %llu uploads, %llu downloads, %llu waits (%llu kernel "
        "launches)\n",
        static_cast<unsigned long long>(loop.uploads),
        static_cast<unsigned long long>(loop.downloads),
        static_cast<unsigned long long>(loop.waits),
        static_cast<unsigned long long>(loop.launches));
    std::printf("host kernel's accumulated frame energy: %.3f\n", energy);
    if (loop.uploads || loop.downloads || loop.waits || !std::isfinite(energy) || energy <= 0)
      status = 1;
    clReleaseMemObject(label_buf);
    clReleaseMemObject(frame_buf);
    clReleaseMemObject(energy_buf);
  } catch (const crbm::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    status = 1;
  }
  clReleaseKernel(slider);
  clReleaseKernel(consume);
  clReleaseProgram(program);
  clReleaseCommandQueue(queue);
  clReleaseContext(context);
  return status;
}
