#pragma once
// A KDL chain of a URDF arm as kdl_parser builds it, for the tests that hold our kernels and our
// closed loop against Orocos KDL (test_urdf_refs.cpp, test_arm_loop.cpp): kdl_parser's tree of the
// file, Tree::getChain(base, tool), with the rigid bodies that hang off the chain through fixed
// joints added to their parent segment by KDL's own arithmetic (getChain keeps only the path).
#include <string>

#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/tree.hpp>

namespace smctune {

/// The inertia of `element`'s segment plus every body fixed below it (through fixed joints only)
/// except `skip`, in the segment's tip frame (= its URDF link frame), by KDL's arithmetic. Bodies
/// beyond a moving joint are left out, as the loader leaves them out.
inline KDL::RigidBodyInertia rigid_body(KDL::SegmentMap::const_iterator element, const std::string& skip) {
  KDL::RigidBodyInertia I = GetTreeElementSegment(element->second).getInertia();
  for (const KDL::SegmentMap::const_iterator& c : GetTreeElementChildren(element->second)) {
    const KDL::Segment& s = GetTreeElementSegment(c->second);
    if (s.getName() == skip || s.getJoint().getType() != KDL::Joint::Fixed) continue;
    I = I + s.pose(0) * rigid_body(c, "");  // pose(0): the child's tip frame in this one
  }
  return I;
}

/// kdl_parser's tree of the file, getChain(base, tool), each segment's off-path fixed bodies added.
inline KDL::Chain kdl_chain(const KDL::Tree& tree, const std::string& base, const std::string& tool) {
  KDL::Chain chain;
  EXPECT_TRUE(tree.getChain(base, tool, chain)) << base << " -> " << tool;
  for (std::size_t i = 0; i < chain.segments.size(); ++i) {
    KDL::Segment& s = chain.segments[i];
    const std::string next = i + 1 < chain.segments.size() ? chain.segments[i + 1].getName() : "";
    s.setInertia(rigid_body(tree.getSegment(s.getName()), next));
  }
  return chain;
}

}  // namespace smctune
