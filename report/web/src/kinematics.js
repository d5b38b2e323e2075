// Forward kinematics of the serial chain that scene.json describes, as the
// C++ model does it (model/src/kinematics.cpp): body i's pose is its parent's
// times the joint's placement times the motion about the joint's z axis.
import * as THREE from 'three';

function placementMatrix(p) {
  const m = new THREE.Matrix4();
  m.compose(new THREE.Vector3(...p.translation),
            new THREE.Quaternion(...p.quaternion), new THREE.Vector3(1, 1, 1));
  return m;
}

export class Chain {
  constructor(robot) {
    this.joints = robot.joints;
    this.placements = robot.joints.map((j) => placementMatrix(j.placement));
    this.tip = robot.tip ? {
      body: robot.tip.body,
      placement: placementMatrix(robot.tip.placement),
    } : null;
    this.motion = new THREE.Matrix4();
  }

  // Body poses (base frame) at q, written into `poses` (length dof).
  bodyPoses(q, poses) {
    let parent = null;
    for (let i = 0; i < this.joints.length; ++i) {
      const pose = poses[i];
      if (parent) pose.multiplyMatrices(parent, this.placements[i]);
      else pose.copy(this.placements[i]);
      if (this.joints[i].type === 'prismatic') {
        this.motion.makeTranslation(0, 0, q[i]);
      } else {
        this.motion.makeRotationZ(q[i]);
      }
      pose.multiply(this.motion);
      parent = pose;
    }
    return poses;
  }

  newPoses() {
    return this.joints.map(() => new THREE.Matrix4());
  }

  // The tip frame's pose from body poses.
  tipPose(poses, out) {
    if (!this.tip) return out.identity();
    const body = this.tip.body < 0 ? new THREE.Matrix4() : poses[this.tip.body];
    return out.multiplyMatrices(body, this.tip.placement);
  }
}
