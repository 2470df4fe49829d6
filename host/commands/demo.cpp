// `umwelt demo`: one small workload (element-wise ops with broadcasting,
// reductions, a scatter-add histogram) run on every backend found, with the
// results compared against the cpu backend. Exit code 1 if any disagree.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "commands/commands.hpp"
#include "commands/options.hpp"
#include "umwelt/umwelt.hpp"

namespace umwelt::cli {
namespace {

struct DemoResult {
  std::vector<float> z;            // clamp(2x+1, -1, 3) * x + row
  float sum = 0, max = 0;          // of z
  std::uint32_t argmax = 0;        // of z
  std::vector<float> col_sums;     // z summed along axis 0
  std::vector<std::uint32_t> hist; // scatter_add of quantised x into 64 bins
  std::uint32_t dropped = 0;
  double ms = 0;
};

DemoResult run(Context& ctx, const std::vector<float>& x, std::size_t rows, std::size_t cols) {
  DemoResult r;
  Tensor tx = ctx.tensor(DType::f32, {rows, cols});
  Tensor row = ctx.tensor(DType::f32, {cols});
  Tensor y = ctx.tensor(DType::f32, {rows, cols});
  Tensor z = ctx.tensor(DType::f32, {rows, cols});
  Tensor sum = ctx.tensor(DType::f32, {1}), max = ctx.tensor(DType::f32, {1});
  Tensor arg = ctx.tensor(DType::u32, {1});
  Tensor cs = ctx.tensor(DType::f32, {cols});
  Tensor bins = ctx.tensor(DType::u32, {rows * cols});
  Tensor hist = ctx.tensor(DType::u32, {64});
  Tensor dropped = ctx.tensor(DType::u32, {1});
  tx.buffer().upload(x);
  std::vector<float> rowv(cols);
  for (std::size_t c = 0; c < cols; ++c) rowv[c] = 0.01f * static_cast<float>(c);
  row.buffer().upload(rowv);
  std::vector<std::uint32_t> binv(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const float b = std::floor((x[i] + 4.0f) * 8.0f);
    binv[i] = b < 0.f ? UINT32_MAX : static_cast<std::uint32_t>(b);  // below the range: a dropped bin
  }
  bins.buffer().upload(binv);

  Event ev;
  ev.append(ops::scale_shift(ctx, tx, y, 2.f, 1.f));
  ev.append(ops::clamp(ctx, y, y, -1.f, 3.f));
  ev.append(ops::mul(ctx, y, tx, z));
  ev.append(ops::add(ctx, z, row, z));  // row broadcasts over rows
  ev.append(ops::reduce(ctx, ops::ReduceOp::sum, z, sum));
  ev.append(ops::reduce(ctx, ops::ReduceOp::max, z, max));
  ev.append(ops::reduce(ctx, ops::ReduceOp::argmax, z, arg));
  ev.append(ops::reduce_axis(ctx, ops::ReduceOp::sum, z, 0, cs));
  ev.append(ops::fill(ctx, hist, 0u));
  ev.append(ops::fill(ctx, dropped, 0u));
  ev.append(ops::scatter_add(ctx, bins, Tensor(), hist, dropped));
  ctx.finish();
  r.ms = static_cast<double>(ev.device_ns()) * 1e-6;
  r.z = z.buffer().download_as<float>();
  r.sum = sum.buffer().download_as<float>()[0];
  r.max = max.buffer().download_as<float>()[0];
  r.argmax = arg.buffer().download_as<std::uint32_t>()[0];
  r.col_sums = cs.buffer().download_as<float>();
  r.hist = hist.buffer().download_as<std::uint32_t>();
  r.dropped = dropped.buffer().download_as<std::uint32_t>()[0];
  return r;
}

// Float results agree within 64 ulp-style units of the sum of magnitudes.
bool close(double a, double b, double scale) { return std::abs(a - b) <= 64 * 1.2e-7 * scale + 1e-30; }

std::string compare(const DemoResult& a, const DemoResult& ref, std::size_t rows) {
  double zabs = 0;
  for (std::size_t i = 0; i < ref.z.size(); ++i) {
    if (!close(a.z[i], ref.z[i], std::abs(ref.z[i]) + 1)) return "element-wise result " + std::to_string(i) + " differs";
    zabs += std::abs(ref.z[i]);
  }
  if (!close(a.sum, ref.sum, zabs)) return "sum differs";
  if (a.max != ref.max || a.argmax != ref.argmax) return "max/argmax differ";
  for (std::size_t c = 0; c < ref.col_sums.size(); ++c)
    if (!close(a.col_sums[c], ref.col_sums[c], 4.0 * static_cast<double>(rows))) return "column sum " + std::to_string(c) + " differs";
  if (a.hist != ref.hist || a.dropped != ref.dropped) return "histogram differs";
  return "";
}
}  // namespace

int demo(const std::vector<std::string>& args) {
  std::size_t rows = 1000, cols = 1000;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--size" && i + 1 < args.size()) {
      rows = cols = parse_count("--size", args[++i], 1, 8192);
    } else {
      std::fprintf(stderr, "umwelt demo: unknown argument `%s`\n", args[i].c_str());
      return 2;
    }
  }
  std::mt19937 rng(7);
  std::normal_distribution<float> dist(0.f, 1.5f);
  std::vector<float> x(rows * cols);
  for (auto& v : x) v = dist(rng);

  std::printf("demo: %zux%zu f32: clamp(2x+1,-1,3)*x + row, sum/max/argmax, column sums, 64-bin scatter-add\n", rows,
              cols);
  ContextOptions cpu_opts;
  cpu_opts.backend = "cpu";
  Context cpu(cpu_opts);
  const DemoResult ref = run(cpu, x, rows, cols);
  std::printf("  %-7s %-52s %8.3f ms  sum %.4f max %.4f argmax %u dropped %u (reference)\n", "cpu",
              cpu.device().name.substr(0, 52).c_str(), ref.ms, ref.sum, ref.max, ref.argmax, ref.dropped);
  int failures = 0;
  for (const auto& report : discover_devices()) {
    if (report.backend == Backend::cpu) continue;
    if (report.devices.empty()) {
      std::printf("  %-7s unavailable: %s\n", std::string(to_string(report.backend)).c_str(),
                  report.unavailable_reason.c_str());
      continue;
    }
    for (const auto& d : report.devices) {
      ContextOptions o;
      o.backend = std::string(to_string(report.backend));
      o.device_index = d.index;
      Context ctx(o);
      const DemoResult r = run(ctx, x, rows, cols);
      const std::string diff = compare(r, ref, rows);
      std::printf("  %-7s %-52s %8.3f ms  sum %.4f max %.4f argmax %u dropped %u  %s\n",
                  std::string(to_string(report.backend)).c_str(), d.name.substr(0, 52).c_str(), r.ms, r.sum, r.max,
                  r.argmax, r.dropped, diff.empty() ? "agrees with cpu" : ("DISAGREES: " + diff).c_str());
      failures += !diff.empty();
    }
  }
  std::printf(failures ? "demo: %d backend(s) disagree\n" : "demo: all backends agree\n", failures);
  return failures ? 1 : 0;
}

}  // namespace umwelt::cli
