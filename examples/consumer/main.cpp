// The smallest umwelt program: a context on whatever `auto` picks, a tensor,
// two kernels, one download.
#include <cstdio>
#include <vector>

#include <umwelt/umwelt.hpp>

int main() {
  umwelt::Context ctx;  // UMWELT_BACKEND=auto|cpu|opencl|vulkan
  umwelt::Tensor x = ctx.tensor(umwelt::DType::f32, {1000});
  umwelt::Tensor total = ctx.tensor(umwelt::DType::f32, {1});
  umwelt::ops::fill(ctx, x, 0.5f);
  umwelt::ops::reduce(ctx, umwelt::ops::ReduceOp::sum, x, total);
  const float sum = total.download<float>()[0];
  std::printf("umwelt %s on %s (%s): sum = %g\n", umwelt::version(), ctx.device().name.c_str(),
              std::string(umwelt::to_string(ctx.backend())).c_str(), sum);
  return sum == 500.f ? 0 : 1;
}
