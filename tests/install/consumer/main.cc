// A downstream program: estimates H from 5 exact correspondences and checks the result.
#include <convexstitch/convexstitch.h>

#include <cmath>
#include <cstdio>

int main() {
  using namespace convexstitch;
  Eigen::Matrix3d H_true;
  H_true << 1.1, 0.05, 20, -0.02, 0.95, -10, 1e-4, -5e-5, 1;
  Points2 src = {{0, 0}, {640, 0}, {640, 480}, {0, 480}, {300, 200}}, dst;
  for (const Point2& p : src) dst.push_back(*ApplyHomography(H_true, p));
  const HomographySolverResult r = SolveHomographyConvexDlt(src, dst);
  if (!r.ok()) {
    std::printf("ConvexDLT failed: %s\n", r.message.c_str());
    return 1;
  }
  const double error = ForwardTransferError(r.H_dst_from_src, Point2(100, 100),
                                            *ApplyHomography(H_true, Point2(100, 100)));
  std::printf("transfer error %.3g px\n", error);
  return error < 1e-6 ? 0 : 1;
}
