// The 3D replay: the arm drawn from its collision primitives (and their
// cover spheres) on a skeleton through its joint origins, the scene's
// objects, the goals, the tip's trace and the paths of the replans.
import * as THREE from 'three';
import {OrbitControls} from 'three/examples/jsm/controls/OrbitControls.js';

import {Chain} from './kinematics.js';

const kArmColor = 0x8a9bb0;
const kObjectColor = 0xd9534f;
const kGoalColor = 0x2e9e44;
const kTraceColor = 0x1f77b4;
const kPlanColor = 0xff7f0e;

function pose(p) {
  const m = new THREE.Matrix4();
  m.compose(new THREE.Vector3(...p.translation),
            new THREE.Quaternion(...p.quaternion), new THREE.Vector3(1, 1, 1));
  return m;
}

// A primitive's geometry in its own frame (capsules and cylinders along z,
// as natmo's geometry has them; three.js builds them along y).
function shapeGeometry(shape) {
  switch (shape.kind) {
    case 'sphere':
      return new THREE.SphereGeometry(shape.radius, 24, 16);
    case 'box':
      return new THREE.BoxGeometry(...shape.size);
    case 'capsule':
      return new THREE.CapsuleGeometry(shape.radius, shape.length, 8, 16)
          .rotateX(Math.PI / 2);
    case 'cylinder':
      return new THREE.CylinderGeometry(shape.radius, shape.radius,
                                        shape.length, 24)
          .rotateX(Math.PI / 2);
    default:
      return null;
  }
}

function line(points, color, dashed) {
  const geometry = new THREE.BufferGeometry().setFromPoints(points);
  const material = dashed ?
      new THREE.LineDashedMaterial({color, dashSize: 0.02, gapSize: 0.015}) :
      new THREE.LineBasicMaterial({color});
  const l = new THREE.Line(geometry, material);
  if (dashed) l.computeLineDistances();
  return l;
}

export class Viewer {
  constructor(container, run) {
    this.run = run;
    const scene = run.scene;
    this.chain = new Chain(scene.robot);
    this.poses = this.chain.newPoses();
    this.dof = scene.robot.joints.length;

    // preserveDrawingBuffer: the browser test reads the canvas's pixels.
    this.renderer = new THREE.WebGLRenderer(
        {antialias: true, preserveDrawingBuffer: true});
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setClearColor(0xf4f6f8);
    container.appendChild(this.renderer.domElement);
    this.canvas = this.renderer.domElement;
    this.container = container;

    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 100);
    this.camera.up.set(0, 0, 1);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.0));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(2, -3, 4);
    this.scene.add(sun);

    this.addFloor();
    this.addObjects(scene.objects || []);
    this.addArm(scene.robot);
    this.addGoals(scene.goals || []);
    this.addTrace();
    this.addPlans();

    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.addEventListener('change', () => this.render());
    this.placeArm(0);  // the camera frames the arm where it starts
    this.frameView();
    this.resize();
    window.addEventListener('resize', () => {
      this.resize();
      this.render();
    });
  }

  addFloor() {
    const grid = new THREE.GridHelper(2, 20, 0xb0b8c0, 0xd8dde2);
    grid.rotateX(Math.PI / 2);  // in the xy plane: z is up
    grid.userData.floor = true;
    this.scene.add(grid);
    this.scene.add(new THREE.AxesHelper(0.15));
  }

  addObjects(objects) {
    const material = new THREE.MeshLambertMaterial(
        {color: kObjectColor, transparent: true, opacity: 0.55});
    for (const o of objects) {
      const geometry = shapeGeometry({...o, kind: o.shape});
      if (!geometry) continue;
      const mesh = new THREE.Mesh(geometry, material);
      mesh.applyMatrix4(pose(o.pose));
      mesh.name = o.name;
      this.scene.add(mesh);
    }
  }

  addArm(robot) {
    this.base = new THREE.Group();
    this.scene.add(this.base);
    this.bodies = robot.joints.map(() => {
      const g = new THREE.Group();
      g.matrixAutoUpdate = false;
      this.scene.add(g);
      return g;
    });
    const solid = new THREE.MeshLambertMaterial(
        {color: kArmColor});
    const sphereMaterial = new THREE.MeshBasicMaterial(
        {color: 0x335577, wireframe: true, transparent: true, opacity: 0.25});
    this.coverSpheres = new THREE.Group();
    for (const shape of robot.shapes || []) {
      const parent = shape.body < 0 ? this.base : this.bodies[shape.body];
      const geometry = shapeGeometry(shape);
      if (geometry) {
        const mesh = new THREE.Mesh(geometry, solid);
        mesh.applyMatrix4(pose(shape.origin));
        parent.add(mesh);
      }
      for (const s of shape.spheres || []) {
        const sphere = new THREE.Mesh(
            new THREE.SphereGeometry(s.radius, 12, 8), sphereMaterial);
        sphere.position.set(...s.center);
        sphere.userData.cover = true;
        parent.add(sphere);
      }
    }
    // The skeleton: base, each joint origin, the tip; a ball per joint.
    const points = new Array(this.dof + 2).fill(0).map(() => new THREE.Vector3());
    this.skeleton = line(points, 0x222222, false);
    this.skeleton.material.linewidth = 2;
    this.scene.add(this.skeleton);
    const ball = new THREE.SphereGeometry(0.012, 12, 8);
    const ballMaterial = new THREE.MeshLambertMaterial({color: 0x333333});
    for (const body of this.bodies) body.add(new THREE.Mesh(ball, ballMaterial));
    this.tipAxes = new THREE.AxesHelper(0.08);
    this.tipAxes.matrixAutoUpdate = false;
    this.scene.add(this.tipAxes);
  }

  setCoverSpheres(visible) {
    this.scene.traverse((o) => {
      if (o.userData.cover) o.visible = visible;
    });
    this.render();
  }

  addGoals(goals) {
    const material = new THREE.MeshLambertMaterial({color: kGoalColor});
    for (const g of goals) {
      if (g.kind === 'point') {
        const marker = new THREE.Mesh(new THREE.SphereGeometry(0.015, 16, 12),
                                      material);
        marker.position.set(...g.target);
        this.scene.add(marker);
        this.goalPoint = marker.position;
      }
    }
    for (const g of goals) {
      if (g.kind !== 'orientation') continue;
      const axes = new THREE.AxesHelper(0.1);
      axes.quaternion.set(...g.quaternion);
      if (this.goalPoint) axes.position.copy(this.goalPoint);
      this.scene.add(axes);
    }
    // A joint goal over every joint: the arm's skeleton there, as a ghost.
    for (const g of goals) {
      if (g.kind !== 'joints' || g.joints.length !== this.dof) continue;
      const q = new Array(this.dof).fill(0);
      g.joints.forEach((j, k) => {
        q[j] = g.target[k];
      });
      const ghost = line(this.skeletonPoints(q), kGoalColor, true);
      this.scene.add(ghost);
      const tip = new THREE.Vector3().setFromMatrixPosition(
          this.chain.tipPose(this.poses, new THREE.Matrix4()));
      const marker = new THREE.Mesh(new THREE.SphereGeometry(0.015, 16, 12),
                                    material);
      marker.position.copy(tip);
      this.scene.add(marker);
    }
  }

  // Base origin, joint origins, tip at q (leaves this.poses at q).
  skeletonPoints(q) {
    this.chain.bodyPoses(q, this.poses);
    const points = [new THREE.Vector3()];
    for (const p of this.poses) points.push(new THREE.Vector3().setFromMatrixPosition(p));
    points.push(new THREE.Vector3().setFromMatrixPosition(
        this.chain.tipPose(this.poses, new THREE.Matrix4())));
    return points;
  }

  frameQ(frame) {
    const q = this.run.trajectory.q;
    return q.map((column) => column[frame]);
  }

  // The tip's path: the logged tip columns, else forward kinematics.
  addTrace() {
    const tr = this.run.trajectory;
    const points = [];
    const frames = tr.t.length;
    const tipPose = new THREE.Matrix4();
    for (let k = 0; k < frames; ++k) {
      if (tr.tip) {
        points.push(new THREE.Vector3(tr.tip[0][k], tr.tip[1][k], tr.tip[2][k]));
      } else {
        this.chain.bodyPoses(this.frameQ(k), this.poses);
        points.push(new THREE.Vector3().setFromMatrixPosition(
            this.chain.tipPose(this.poses, tipPose)));
      }
    }
    this.tracePoints = points;
    if (points.length > 1) this.scene.add(line(points, kTraceColor, false));
    this.tipMarker = new THREE.Mesh(new THREE.SphereGeometry(0.01, 12, 8),
                                    new THREE.MeshBasicMaterial({color: kTraceColor}));
    this.scene.add(this.tipMarker);
  }

  // Each replan's path, start to goal, as the tip would follow it.
  addPlans() {
    const replans = (this.run.summary && this.run.summary.replans) || [];
    const tipPose = new THREE.Matrix4();
    this.planCount = 0;
    for (const r of replans) {
      if (!Array.isArray(r.path) || r.path.length < 2) continue;
      const points = [];
      // Between waypoints too: a straight joint-space segment is curved in
      // space.
      for (let w = 0; w + 1 < r.path.length; ++w) {
        for (let s = 0; s < 10; ++s) {
          const a = s / 10;
          const q = r.path[w].map((v, j) => v + a * (r.path[w + 1][j] - v));
          this.chain.bodyPoses(q, this.poses);
          points.push(new THREE.Vector3().setFromMatrixPosition(
              this.chain.tipPose(this.poses, tipPose)));
        }
      }
      this.chain.bodyPoses(r.path[r.path.length - 1], this.poses);
      points.push(new THREE.Vector3().setFromMatrixPosition(
          this.chain.tipPose(this.poses, tipPose)));
      this.scene.add(line(points, kPlanColor, true));
      const ball = new THREE.SphereGeometry(0.008, 10, 8);
      const m = new THREE.MeshBasicMaterial({color: kPlanColor});
      for (const q of r.path) {
        this.chain.bodyPoses(q, this.poses);
        const b = new THREE.Mesh(ball, m);
        b.position.setFromMatrixPosition(this.chain.tipPose(this.poses, tipPose));
        this.scene.add(b);
      }
      ++this.planCount;
    }
  }

  // The largest distance between the tip by this page's forward kinematics
  // and the tip the run logged (null when it logged none).
  tipError() {
    const tr = this.run.trajectory;
    if (!tr.tip) return null;
    const tipPose = new THREE.Matrix4();
    const p = new THREE.Vector3();
    let worst = 0;
    for (let k = 0; k < tr.t.length; ++k) {
      this.chain.bodyPoses(this.frameQ(k), this.poses);
      p.setFromMatrixPosition(this.chain.tipPose(this.poses, tipPose));
      worst = Math.max(worst, p.distanceTo(new THREE.Vector3(tr.tip[0][k], tr.tip[1][k], tr.tip[2][k])));
    }
    return worst;
  }

  // The camera on the arm, the objects and the paths (not the floor).
  frameView() {
    this.scene.updateMatrixWorld(true);
    const box = new THREE.Box3();
    for (const o of this.scene.children) {
      if (o.userData.floor) continue;
      box.expandByObject(o);
    }
    const center = box.getCenter(new THREE.Vector3());
    const size = box.getSize(new THREE.Vector3()).length();
    const radius = Math.min(Math.max(size * 0.5, 0.3), 4);
    this.controls.target.copy(center);
    this.camera.position.copy(center).add(
        new THREE.Vector3(0.9, -1.7, 0.8).normalize().multiplyScalar(radius * 2.2));
    this.controls.update();
  }

  resize() {
    const w = Math.max(this.container.clientWidth, 200);
    const h = Math.max(this.container.clientHeight, 200);
    this.renderer.setSize(w, h, false);
    this.canvas.style.width = '100%';
    this.canvas.style.height = '100%';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  // Shows logged frame `frame`.
  showFrame(frame) {
    this.placeArm(frame);
    this.render();
  }

  placeArm(frame) {
    const q = this.frameQ(frame);
    const points = this.skeletonPoints(q);
    this.bodies.forEach((b, i) => {
      b.matrix.copy(this.poses[i]);
      b.matrixWorldNeedsUpdate = true;
    });
    this.skeleton.geometry.setFromPoints(points);
    this.tipAxes.matrix.copy(this.chain.tipPose(this.poses, new THREE.Matrix4()));
    this.tipAxes.matrixWorldNeedsUpdate = true;
    if (this.tracePoints[frame]) this.tipMarker.position.copy(this.tracePoints[frame]);
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }
}
