// Pinocchio's own code generation (CppADCodeGen) of M, C, G, nle and tau, as C sources.
// Usage: cppadcg_generate MODEL.txt OUT_DIR. Writes, per function F, the C sources of the
// CppADCodeGen model "F" (entry point F_forward_zero) into OUT_DIR/F/. Nothing is compiled here:
// benchmarks/bench_anchor.py compiles these sources with the same flags as smcgen's C and times
// both in one driver. M is CodeGenCRBA (the upper triangle, n(n+1)/2 values), tau CodeGenRNEA;
// G, C and nle are the small CodeGenBase subclasses below (Pinocchio ships none for them).
#include <pinocchio/codegen/cppadcg-algo.hpp>

#include <cstdio>
#include <string>

#include "pin_model.hpp"

namespace {

using Base = pinocchio::CodeGenBase<double>;

// The library's source generator is protected in CodeGenBase: expose "save the sources".
template <class Gen>
struct Saved : Gen {
  using Gen::Gen;
  void save(const std::string &folder) {
    this->build_jacobian = false;  // only the function values are timed
    this->initLib();
    // (ModelLibraryCSourceGen::saveSources does not compile in CppADCodeGen 2.4.3.)
    CppAD::cg::SaveFilesModelLibraryProcessor<double>::saveLibrarySourcesTo(*this->libcgen_ptr, folder);
  }
};

// G(q) = computeGeneralizedGravity.
struct CodeGenGravity : Base {
  explicit CodeGenGravity(const Model &model) : Base(model, model.nq, model.nv, "G", "cg_G") {}
  void buildMap() override {
    CppAD::Independent(ad_X);
    ADConfigVectorType q = ad_X.head(ad_model.nq);
    ad_Y = pinocchio::computeGeneralizedGravity(ad_model, ad_data, q);
    ad_fun.Dependent(ad_X, ad_Y);
    ad_fun.optimize("no_compare_op");
  }
};

// C(q, v) = computeCoriolisMatrix, all n x n entries, row-major.
struct CodeGenCoriolis : Base {
  explicit CodeGenCoriolis(const Model &model)
  : Base(model, model.nq + model.nv, model.nv * model.nv, "C", "cg_C") {}
  void buildMap() override {
    CppAD::Independent(ad_X);
    ADConfigVectorType q = ad_X.head(ad_model.nq);
    ADTangentVectorType v = ad_X.tail(ad_model.nv);
    pinocchio::computeCoriolisMatrix(ad_model, ad_data, q, v);
    for (Eigen::Index i = 0; i < ad_model.nv; ++i)
      for (Eigen::Index j = 0; j < ad_model.nv; ++j) ad_Y[i * ad_model.nv + j] = ad_data.C(i, j);
    ad_fun.Dependent(ad_X, ad_Y);
    ad_fun.optimize("no_compare_op");
  }
};

// nle(q, v) = C(q, v) v + G(q) = nonLinearEffects (an RNEA with zero acceleration).
struct CodeGenNle : Base {
  explicit CodeGenNle(const Model &model) : Base(model, model.nq + model.nv, model.nv, "nle", "cg_nle") {}
  void buildMap() override {
    CppAD::Independent(ad_X);
    ADConfigVectorType q = ad_X.head(ad_model.nq);
    ADTangentVectorType v = ad_X.tail(ad_model.nv);
    ad_Y = pinocchio::nonLinearEffects(ad_model, ad_data, q, v);
    ad_fun.Dependent(ad_X, ad_Y);
    ad_fun.optimize("no_compare_op");
  }
};

}  // namespace

int main(int argc, char **argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MODEL.txt OUT_DIR\n", argv[0]);
    return 2;
  }
  const pinocchio::Model model = read_model(argv[1]);
  const std::string out = argv[2];
  CppAD::cg::system::createFolder(out);
  Saved<pinocchio::CodeGenCRBA<double>>(model, "M", "cg_M").save(out + "/M");
  Saved<CodeGenCoriolis>(model).save(out + "/C");
  Saved<CodeGenGravity>(model).save(out + "/G");
  Saved<CodeGenNle>(model).save(out + "/nle");
  Saved<pinocchio::CodeGenRNEA<double>>(model, "tau", "cg_tau").save(out + "/tau");
  return 0;
}
