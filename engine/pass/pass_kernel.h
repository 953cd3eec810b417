// Builds the compute kernel of one pass for a formula: assemble the shader
// (codegen/glsl.h), compile it at run time (codegen/compiler.h, SPIR-V cache),
// create the pipeline (vk/compute.h). The one place every pass goes through.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "codegen/glsl.h"
#include "vk/compute.h"

namespace beamcast {

struct PassKernel {
  std::unique_ptr<vk::Kernel> kernel;
  bool spirv_from_cache = false;
};

PassKernel build_pass_kernel(const vk::Context& ctx, const Expr& e, const std::string& pass,
                             const std::vector<Evaluator>& evaluators, const ShaderOptions& so,
                             std::vector<VkDescriptorType> bindings, const std::string& name, uint32_t push_bytes = 0);

// The formula's parameter buffer (shaders/common/types.h kParamSet), which
// every kernel of build_pass_kernel reads: a frame's parameter values are a
// write here, never a new pipeline. Host-visible and coherent, so a write
// between two submissions is the next frame's.
class ParamBuffer {
 public:
  // Sized for e's slots (expr.h param_slots) and filled at e's values.
  ParamBuffer(const vk::Context& ctx, const Expr& e);
  // e's values (a formula of the same slots) into the buffer; throws
  // param_buffer_data's ParseError.
  void write(const Expr& e);
  const vk::Buffer& buffer() const { return *buffer_; }

 private:
  std::unique_ptr<vk::Buffer> buffer_;
};

// One pass of a batch: build_pass_kernel's arguments.
struct PassKernelSpec {
  std::string pass;
  std::vector<Evaluator> evaluators;
  ShaderOptions options;
  std::vector<VkDescriptorType> bindings;
  std::string name;
  uint32_t push_bytes = 0;
};

// Builds every spec's kernel, each on one of the available cores (the
// assembly, the SPIR-V compile or cache read, the pipeline creation: the
// driver compiles each pipeline on the calling thread), in `specs`' order.
std::vector<PassKernel> build_pass_kernels(const vk::Context& ctx, const Expr& e,
                                           const std::vector<PassKernelSpec>& specs);

}  // namespace beamcast
