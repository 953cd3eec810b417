#include "pass/pass_kernel.h"

#include "codegen/compiler.h"

namespace beamcast {

PassKernel build_pass_kernel(const vk::Context& ctx, const Expr& e, const std::string& pass,
                             const std::vector<Evaluator>& evaluators, const ShaderOptions& so,
                             std::vector<VkDescriptorType> bindings, const std::string& name, uint32_t push_bytes) {
  CompileResult spv = compile_compute(assemble_shader(e, pass, evaluators, so), pass);
  return {std::make_unique<vk::Kernel>(ctx, spv.spirv, std::move(bindings), name, push_bytes), spv.from_cache};
}

}  // namespace beamcast
