// ONNX Constant: a tensor used at load.
// Each op's support-table row (docs/ONNX.md) is defined beside its builder.
#include "../importer.hpp"

namespace umwelt::onnx {
namespace {

void build_constant(Importer& im, const NodeProto& n) {
  DecodedTensor t;
  if (const AttributeProto* a = im.attr("value")) {
    if (a->type() != AttributeProto::TENSOR) im.fail("attribute `value` must be a tensor");
    t = decode(a->t(), im.where() + "attribute `value`");
  } else if (im.attr("value_float")) {
    t.dtype = ::onnx::TensorProto_DataType_FLOAT;
    t.f32 = {im.attr_float("value_float", 0.f)};
  } else if (const AttributeProto* fs = im.attr("value_floats")) {
    t.dtype = ::onnx::TensorProto_DataType_FLOAT;
    t.f32.assign(fs->floats().begin(), fs->floats().end());
    t.shape = {t.f32.size()};
  } else if (im.attr("value_int")) {
    t.dtype = ::onnx::TensorProto_DataType_INT64;
    t.i64 = {im.attr_int("value_int", 0)};
  } else if (im.attr("value_ints")) {
    t.dtype = ::onnx::TensorProto_DataType_INT64;
    t.i64 = im.attr_ints("value_ints");
    t.shape = {t.i64.size()};
  } else {
    im.fail("needs one of the attributes value, value_float(s), value_int(s)");
  }
  (void)n;
  im.define_constant(std::move(t));
}

}  // namespace

const OpEntry op_Constant{{"Constant",
                           6,
                           17,
                           {"value", "value_float", "value_floats", "value_int", "value_ints"},
                           "FLOAT or integer tensors, used at load"},
                          build_constant};

}  // namespace umwelt::onnx
