#include "pass/pass_kernel.h"

#include "codegen/compiler.h"

namespace beamcast {

PassKernel build_pass_kernel(const vk::Context& ctx, const Expr& e, const std::string& pass,
                             const std::vector<Evaluator>& evaluators, const ShaderOptions& so,
                             std::vector<VkDescriptorType> bindings, const std::string& name, uint32_t push_bytes) {
  CompileResult spv = compile_compute(assemble_shader(e, pass, evaluators, so), pass);
  return {std::make_unique<vk::Kernel>(ctx, spv.spirv, std::move(bindings), name, push_bytes), spv.from_cache};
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
