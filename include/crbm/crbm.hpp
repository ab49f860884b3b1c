// crbm: conditional RBMs, factored conditional RBMs and conditional deep belief nets for human
// motion. The umbrella header: the whole C++ user API in one include (docs/models.md tours it).
// Not included: the C API (crbm/crbm.h), the OpenCL interop of host applications (crbm/opencl.hpp,
// which needs the OpenCL headers) and a backend implementer's interface (crbm/impl/).
//
// Before crbm 0.2 this header declared the CRBM model (ConditionalRbm, Rbm); it still does,
// through crbm/conditional_rbm.hpp, so code that included it for them still compiles.
#pragma once

#include "crbm/autoregression.hpp"
#include "crbm/backend.hpp"
#include "crbm/conditional_dbn.hpp"
#include "crbm/conditional_rbm.hpp"
#include "crbm/error.hpp"
#include "crbm/evaluation.hpp"
#include "crbm/export.hpp"
#include "crbm/factored_conditional_rbm.hpp"
#include "crbm/files.hpp"
#include "crbm/generation.hpp"
#include "crbm/host_sequence.hpp"
#include "crbm/instrumentation.hpp"
#include "crbm/io.hpp"
#include "crbm/model.hpp"
#include "crbm/model_factory.hpp"
#include "crbm/model_file.hpp"
#include "crbm/motion/bvh.hpp"
#include "crbm/motion/dataset.hpp"
#include "crbm/motion/feature_files.hpp"
#include "crbm/motion/features.hpp"
#include "crbm/motion/foot_cleanup.hpp"
#include "crbm/motion/kinematics.hpp"
#include "crbm/motion/motion_stream.hpp"
#include "crbm/motion/synthetic_gait.hpp"
#include "crbm/motion/training_data.hpp"
#include "crbm/motion/viewer.hpp"
#include "crbm/motion_quality.hpp"
#include "crbm/registry.hpp"
#include "crbm/rng.hpp"
#include "crbm/sequence_data.hpp"
#include "crbm/tensor.hpp"
#include "crbm/text.hpp"
#include "crbm/training.hpp"
#include "crbm/version.hpp"
#include "crbm/workflow.hpp"
