#include "pass/pass_kernel.h"

#include <cstring>

#include "codegen/compiler.h"
#include "util/error.h"

namespace beamcast {

PassKernel build_pass_kernel(const vk::Context& ctx, const Expr& e, const std::string& pass,
                             const std::vector<Evaluator>& evaluators, const ShaderOptions& so,
                             std::vector<VkDescriptorType> bindings, const std::string& name, uint32_t push_bytes) {
  CompileResult spv = compile_compute(assemble_shader(e, pass, evaluators, so), pass);
  // Every pass gets the parameter set: the shader assembly declares it in all.
  return {std::make_unique<vk::Kernel>(ctx, spv.spirv, std::move(bindings), name, push_bytes, true), spv.from_cache};
}

ParamBuffer::ParamBuffer(const vk::Context& ctx, const Expr& e) {
  const std::vector<float> data = param_buffer_data(e);
  buffer_ = std::make_unique<vk::Buffer>(ctx, data.size() * sizeof(float), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  write(e);
}

void ParamBuffer::write(const Expr& e) {
  const std::vector<float> data = param_buffer_data(e);
  if (data.size() * sizeof(float) != buffer_->size())
    throw Error(ErrorKind::Internal, "parameter buffer: the formula's slots changed");
  std::memcpy(buffer_->data(), data.data(), buffer_->size());
}

std::vector<PassKernel> build_pass_kernels(const vk::Context& ctx, const Expr& e,
                                           const std::vector<PassKernelSpec>& specs) {
  std::vector<PassKernel> out(specs.size());
  vk::run_parallel(specs.size(), [&](size_t i) {
    const PassKernelSpec& s = specs[i];
    out[i] = build_pass_kernel(ctx, e, s.pass, s.evaluators, s.options, s.bindings, s.name, s.push_bytes);
  });
  return out;
}

}  // namespace beamcast
