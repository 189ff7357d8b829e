"""Writes robots/kr16/kr16.urdf, robots/kr16/kr16_suction.urdf and robots/meka/meka.urdf (and their package.xml) from the
kinematic facts in shared/reference/robots_and_sensors.md: joint origins, axes and limits as
published; collision and visual boxes enveloping each link's bounding box (+5 mm); inertias of
those boxes. The Meka arm and hand get several boxes and cylinders each, fitted by envelope.py
to the real links' collision meshes (read from the reference meka_description, never copied;
set MEKA_DESCRIPTION if it is not at ../../shared/reference/meka/meka_description). Run from
robots/: python3 generate_urdfs.py. The URDFs are the source of truth; this script records how
they were made."""
import math, os
import envelope
def f(x):
    if abs(x) <= 1e-12: return '0'
    if abs(x) < 1e-3: return '%.6g' % x
    return ('%.6f' % x).rstrip('0').rstrip('.')
def v(*a): return ' '.join(f(x) for x in a)
def inertia(m, s):
    if len(s) == 2:  # cylinder along x (after its rpy)
        r, L = s; return (m*r*r/2, m*(3*r*r+L*L)/12, m*(3*r*r+L*L)/12)
    sx, sy, sz = s
    return (m/12*(sy*sy+sz*sz), m/12*(sx*sx+sz*sz), m/12*(sx*sx+sy*sy))
def box_link(name, m, boxes, mu=None, com=None, material='orange', cylinder_along_z=False, principal=None):
    (c, s, _) = boxes[0]
    com = com or c
    ixx, iyy, izz = inertia(m, s)
    if cylinder_along_z:
        r, L = s; ixx, iyy, izz = m*(3*r*r+L*L)/12, m*(3*r*r+L*L)/12, m*r*r/2
    if principal: ixx, iyy, izz = principal
    out = [f'  <link name="{name}">',
           f'    <inertial>', f'      <origin xyz="{v(*com)}" rpy="0 0 0"/>', f'      <mass value="{f(m)}"/>',
           f'      <inertia ixx="{f(ixx)}" ixy="0" ixz="0" iyy="{f(iyy)}" iyz="0" izz="{f(izz)}"/>', '    </inertial>']
    for (c, s, rpy) in boxes:
        geo = f'<box size="{v(*s)}"/>' if len(s) == 3 else f'<cylinder radius="{f(s[0])}" length="{f(s[1])}"/>'
        for tag in ('visual', 'collision'):
            out += [f'    <{tag}>', f'      <origin xyz="{v(*c)}" rpy="{v(*rpy)}"/>', f'      <geometry>{geo}</geometry>']
            if tag == 'visual': out.append(f'      <material name="{material}"/>')
            out.append(f'    </{tag}>')
    out.append('  </link>')
    if mu is not None:
        out += [f'  <gazebo reference="{name}">', f'    <mu1>{f(mu)}</mu1>', f'    <mu2>{f(mu)}</mu2>', '  </gazebo>']
    return '\n'.join(out)
def sphere_link(name, m, r, material='white'):
    i = 2/5*m*r*r
    out = [f'  <link name="{name}">', '    <inertial>', '      <origin xyz="0 0 0" rpy="0 0 0"/>', f'      <mass value="{f(m)}"/>',
           f'      <inertia ixx="{f(i)}" ixy="0" ixz="0" iyy="{f(i)}" iyz="0" izz="{f(i)}"/>', '    </inertial>']
    for tag in ('visual', 'collision'):
        out += [f'    <{tag}>', '      <origin xyz="0 0 0" rpy="0 0 0"/>', f'      <geometry><sphere radius="{f(r)}"/></geometry>']
        if tag == 'visual': out.append(f'      <material name="{material}"/>')
        out.append(f'    </{tag}>')
    out.append('  </link>')
    return '\n'.join(out)
def empty_link(name, comment=''):
    return (f'  <!-- {comment} -->\n' if comment else '') + f'  <link name="{name}"/>'
def joint(name, typ, parent, child, xyz=(0,0,0), rpy=(0,0,0), axis=None, lim=None, damping=None, mimic=None):
    out = [f'  <joint name="{name}" type="{typ}">', f'    <origin xyz="{v(*xyz)}" rpy="{v(*rpy)}"/>',
           f'    <parent link="{parent}"/>', f'    <child link="{child}"/>']
    if axis: out.append(f'    <axis xyz="{v(*axis)}"/>')
    if lim:
        lo, hi, vel, eff, acc = lim
        out.append(f'    <limit lower="{lo!r}" upper="{hi!r}" velocity="{vel!r}" effort="{f(eff)}" acceleration="{f(acc)}"/>')
    if damping is not None: out.append(f'    <dynamics damping="{f(damping)}" friction="0"/>')
    if mimic: out.append(f'    <mimic joint="{mimic}" multiplier="1" offset="0"/>')
    out.append('  </joint>')
    return '\n'.join(out)
def env(lo, hi, pad=0.005):
    c = tuple((a+b)/2 for a, b in zip(lo, hi)); s = tuple(b-a+2*pad for a, b in zip(lo, hi)); return (c, s, (0,0,0))
def shapes_link(name, m, shapes, mu=None, material='silver'):
    """A link whose visual and collision geometry is `shapes` (envelope.py's boxes and
    cylinders) and whose inertia is that of their union at uniform density."""
    com, I = envelope.mass_properties(shapes, m)
    out = [f'  <link name="{name}">', '    <inertial>', f'      <origin xyz="{v(*com)}" rpy="0 0 0"/>', f'      <mass value="{f(m)}"/>',
           f'      <inertia ixx="{f(I[0][0])}" ixy="{f(I[0][1])}" ixz="{f(I[0][2])}" iyy="{f(I[1][1])}" iyz="{f(I[1][2])}" izz="{f(I[2][2])}"/>', '    </inertial>']
    for s in shapes:
        xyz, rpy, (kind, dims) = envelope.urdf_origin_and_geometry(s)
        geo = f'<box size="{v(*dims)}"/>' if kind == 'box' else f'<cylinder radius="{f(dims[0])}" length="{f(dims[1])}"/>'
        for tag in ('visual', 'collision'):
            out += [f'    <{tag}>', f'      <origin xyz="{v(*xyz)}" rpy="{v(*rpy)}"/>', f'      <geometry>{geo}</geometry>']
            if tag == 'visual': out.append(f'      <material name="{material}"/>')
            out.append(f'    </{tag}>')
    out.append('  </link>')
    if mu is not None:
        out += [f'  <gazebo reference="{name}">', f'    <mu1>{f(mu)}</mu1>', f'    <mu2>{f(mu)}</mu2>', '  </gazebo>']
    return '\n'.join(out)
def meka_envelopes():
    """Shapes for our Meka arm and hand links, each fitted to the real link(s) it stands for
    (uta.urdf, all joints at zero): the arm links one to one; our palm carries the real palm
    and, separately fitted, the thumb (straight, as at zero); our two fingers are the real
    index, ring and pinky fingers (straight) cut at the palm's y = 0 plane: the left (+y) one
    holds the index finger and the ring finger's +y half, the right one the pinky and the
    other half, so at opening 0 our hand holds the whole real hand. Also prints each fit's
    worst reach beyond the real mesh's convex hull."""
    root = os.environ.get('MEKA_DESCRIPTION', '../../shared/reference/meka/meka_description')
    if not os.path.isfile(f'{root}/robots/uta.urdf'):
        raise SystemExit(f'generate_urdfs.py: the Meka arm shapes are fitted to the real meshes, and {root}/robots/uta.urdf is missing (set MEKA_DESCRIPTION)')
    ref = envelope.Reference(f'{root}/robots/uta.urdf', root)
    out = {}
    def fitted(key, tris):
        exc, vol, shapes = envelope.envelope(tris)
        print(f'{key}: {len(shapes)} shapes, {vol*1e6:.0f} cm^3, at most {exc*1000:.1f} mm beyond the real hull')
        return shapes
    for link in ('shoulderupper_RIGHT', 'shoulderpitch_RIGHT', 'bicep_RIGHT', 'elbowclevis_RIGHT', 'wrist_RIGHT', 'handmount_RIGHT', 'palm'):
        out[link] = fitted(link, ref.mesh(link))
    in_palm = lambda l: envelope.transformed(ref.mesh(l), ref.pose(l, 'palm'))
    out['palm'] += fitted('thumb', [t for l in ('thumb0', 'thumb1', 'thumb2') for t in in_palm(l)])
    finger_from_palm = envelope.Pose(t=(0, 0, 0.117))  # our finger joints sit at palm (0, 0, -0.117)
    for ours, finger, keep_below in (('hand_finger_left', 'index', False), ('hand_finger_right', 'pinky', True)):
        tris = [t for k in range(3) for t in in_palm(f'{finger}{k}')]
        tris += [p for k in range(3) for p in envelope.clip_all([list(t) for t in in_palm(f'ring{k}')], 1, 0.0, keep_below)]
        out[ours] = fitted(ours, envelope.transformed(tris, finger_from_palm))
    return out
d2r = math.pi/180
vel156 = 156*d2r; vel330 = 330*d2r; vel615 = 615*d2r
def kr_header(tool):
    return ['<?xml version="1.0"?>',
f'<!-- KUKA KR 16-2 with {tool}, written for celltwin from the facts in',
'     shared/reference/robots_and_sensors.md §1 (not derived from any vendor mesh or file).',
'     Kinematic chain, joint names, axes, position and velocity limits and the flange/tool0',
'     frames are exactly those of ros-industrial kuka_kr16_support (kr16_2_macro.xacro).',
'     Geometry: boxes enveloping each link\'s real collision mesh (bounding boxes of §1.1, plus',
'     5 mm). Masses: our estimates summing to about 233 kg (KUKA quotes about 235 kg);',
'     inertias are those of the envelope boxes. Efforts and accelerations are plausible',
'     values for a 16 kg-payload arm, not datasheet figures (none was available). -->',
'<robot name="kr16">']
kr_arm = [
'  <material name="orange"><color rgba="1 0.4 0 1"/></material>',
'  <material name="black"><color rgba="0.12 0.12 0.12 1"/></material>',
'  <material name="grey"><color rgba="0.55 0.55 0.58 1"/></material>',
'  <material name="pad"><color rgba="0.2 0.2 0.25 1"/></material>',
'  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>',
box_link('base_link', 72.0, [env((-0.402,-0.268,0),(0.282,0.268,0.397))], material='black'),
box_link('link_1', 60.0, [env((-0.27,-0.27,-0.291),(0.393,0.27,0.171))]),
box_link('link_2', 42.0, [env((-0.091,-0.277,-0.110),(0.773,-0.077,0.110))]),
box_link('link_3', 38.0, [env((-0.356,-0.117,-0.173),(0.403,0.213,0.115))]),
box_link('link_4', 12.0, [env((-0.268,-0.077,-0.077),(0.063,0.077,0.077))]),
box_link('link_5', 6.5, [env((-0.059,-0.094,-0.06),(0.148,0.106,0.06))]),
box_link('link_6', 0.8, [((0.152,0,0),(0.044,0.022),(0,math.pi/2,0))], com=(0.152,0,0), material='grey'),
empty_link('base', 'KUKA $ROBROOT frame (identity)'),
empty_link('flange', 'REP-199 attachment frame: x out of the flange'),
empty_link('tool0', 'KUKA $TOOL frame: z out of the flange'),
joint('base_link-base', 'fixed', 'base_link', 'base'),
joint('joint_a1', 'revolute', 'base_link', 'link_1', (0,0,0.675), axis=(0,0,-1), lim=(-3.22885911619, 3.22885911619, vel156, 3400, 8), damping=20),
joint('joint_a2', 'revolute', 'link_1', 'link_2', (0.26,0,0), axis=(0,1,0), lim=(-2.70526034059, 0.610865238198, vel156, 3400, 8), damping=20),
joint('joint_a3', 'revolute', 'link_2', 'link_3', (0.68,0,0), axis=(0,1,0), lim=(-2.26892802759, 2.68780704807, vel156, 1800, 8), damping=10),
joint('joint_a4', 'revolute', 'link_3', 'link_4', (0.67,0,-0.035), axis=(-1,0,0), lim=(-6.10865238198, 6.10865238198, vel330, 420, 16), damping=2),
joint('joint_a5', 'revolute', 'link_4', 'link_5', axis=(0,1,0), lim=(-2.26892802759, 2.26892802759, vel330, 420, 16), damping=2),
joint('joint_a6', 'revolute', 'link_5', 'link_6', axis=(-1,0,0), lim=(-6.10865238198, 6.10865238198, vel615, 220, 30), damping=1),
joint('joint_a6-flange', 'fixed', 'link_6', 'flange', (0.158,0,0)),

joint('flange-tool0', 'fixed', 'flange', 'tool0', rpy=(0,math.pi/2,0))]
def calib_marker(parent, bracket_box, marker_xyz=(0,0.13,0.028)):
    return [box_link('calib_bracket', 0.05, [bracket_box], material='grey'),
box_link('calib_marker', 0.005, [((0,0,0),(0.015,0.002),(0,0,0))], material='white', cylinder_along_z=True),
joint(f'{parent}-calib_bracket', 'fixed', parent, 'calib_bracket'),
joint('calib_bracket-calib_marker', 'fixed', 'calib_bracket', 'calib_marker', marker_xyz)]
kr_gripper = [
'  <!-- Parallel-jaw gripper on tool0: two fingers sliding along ±y, 0–100 mm opening,',
'       80 N per finger, rubber pads (friction 1.2). `tcp` lies between the pads, 10 mm',
'       above the finger tips. -->',
box_link('gripper_base', 1.8, [((0,0,0.035),(0.07,0.14,0.07),(0,0,0))], material='grey'),
box_link('finger_left', 0.15, [((0,0.008,0.045),(0.024,0.016,0.09),(0,0,0))], mu=1.2, material='pad'),
box_link('finger_right', 0.15, [((0,-0.008,0.045),(0.024,0.016,0.09),(0,0,0))], mu=1.2, material='pad'),
empty_link('tcp', 'tool centre point between the pads'),
'  <!-- Hand-eye calibration marker: a matte white disc (15 mm radius, 2 mm thick) facing away',
'       from the fingers, on a bracket reaching 13 cm along the tool\'s +y from the top of the',
'       gripper: seen from above it is clear of the wrist and evenly lit, so its image centroid',
'       is its centre. The calib_marker frame is the disc\'s centre. -->',
*calib_marker('gripper_base', ((0,0.095,0.035),(0.012,0.05,0.012),(0,0,0))),
joint('tool0-gripper_base', 'fixed', 'tool0', 'gripper_base'),
joint('gripper_finger_left', 'prismatic', 'gripper_base', 'finger_left', (0,0,0.07), axis=(0,1,0), lim=(0.0, 0.05, 0.15, 80, 1.5), damping=5),
joint('gripper_finger_right', 'prismatic', 'gripper_base', 'finger_right', (0,0,0.07), axis=(0,-1,0), lim=(0.0, 0.05, 0.15, 80, 1.5), damping=5, mimic='gripper_finger_left'),
joint('gripper_base-tcp', 'fixed', 'gripper_base', 'tcp', (0,0,0.15)),
'</robot>', '']
open('kr16/kr16.urdf','w').write('\n'.join(kr_header('a parallel-jaw gripper') + kr_arm + kr_gripper))
# The suction variant: the same arm with a vacuum lance for bin picking (a parallel-jaw
# gripper cannot get its fingers between heaped parts).
SUCTION_CUP_Z = 0.34   # cup face from tool0 (the flange), m
def stacked_cylinders(parts):
    # (mass, radius, z0, z1) cylinders along z -> total mass, centre of mass, principal inertias.
    m = sum(p[0] for p in parts); zc = sum(p[0]*(p[2]+p[3])/2 for p in parts)/m
    ixx = sum(mi*(3*r*r+(z1-z0)**2)/12 + mi*((z0+z1)/2-zc)**2 for mi, r, z0, z1 in parts)
    izz = sum(mi*r*r/2 for mi, r, z0, z1 in parts)
    return m, zc, (ixx, ixx, izz)
tool_m, tool_zc, tool_i = stacked_cylinders([(0.45, 0.04, 0.0, 0.05), (0.18, 0.008, 0.05, 0.32)])
kr_suction = [
'  <!-- Vacuum suction tool on tool0: a flange adapter (80 mm diameter, 50 mm long, carrying',
'       the vacuum connection), a slim lance (16 mm tube, 270 mm) that reaches between heaped',
'       parts and keeps the wrist above the bin walls, and a 16 mm bellows cup (20 mm long).',
'       The collision shapes are these cylinders. `suction_cup` is the centre of the sealing',
'       lip with z along the cup axis out of the face (340 mm from the flange); `tcp` is the',
'       same frame. The vacuum (cup radius, pressure, seal tolerances) is set in the world',
'       file ([robots.suction], worlds/README.md). Rubber lip: friction 1.0. -->',
box_link('suction_tool', tool_m, [((0,0,0.025),(0.04,0.05),(0,0,0)), ((0,0,0.185),(0.008,0.27),(0,0,0))], com=(0,0,tool_zc), material='grey', principal=tool_i),
box_link('suction_cup', 0.02, [((0,0,-0.01),(0.008,0.02),(0,0,0))], mu=1.0, material='pad', cylinder_along_z=True),
empty_link('tcp', 'tool centre point: the centre of the cup lip'),
'  <!-- No calibration marker on this tool: over the bin the wrist hides anything on the',
'       lance from the DFD sensor above, and a bracket near the cup strikes the bin walls. The',
'       cell calibrates hand-eye by placing a calibration cube with the cup instead. -->',
joint('tool0-suction_tool', 'fixed', 'tool0', 'suction_tool'),
joint('suction_tool-suction_cup', 'fixed', 'suction_tool', 'suction_cup', (0,0,SUCTION_CUP_Z)),
joint('suction_cup-tcp', 'fixed', 'suction_cup', 'tcp'),
'</robot>', '']
open('kr16/kr16_suction.urdf','w').write('\n'.join(kr_header('a vacuum suction tool') + kr_arm + kr_suction))
ENV = meka_envelopes()
mk = ['<?xml version="1.0"?>',
'<!-- Meka T2 torso + A2 7-DOF right arm + S2 head, with a SwissRanger SR4000 on the trunk and a',
'     simple two-finger hand at the palm, written for celltwin from the facts in',
'     shared/reference/robots_and_sensors.md §2. Joint names, origins, axes and limits are those',
'     of meka_description uta.urdf (T2R3 + A2R3 right + S2R1); the arm keeps its link names',
'     (upper … handmount_RIGHT, palm). Torso j2 is a mechanical slave of j1 (mimic, ratio 1).',
'     The torso joints, continuous in uta.urdf with limits attached, are revolute here so the',
'     limits hold. Geometry: torso and head boxes envelope each link\'s collision mesh (+5 mm);',
'     the arm and hand carry boxes and cylinders of our own fitted to the real links\' meshes',
'     (every vertex inside, +3 mm; see generate_urdfs.py and envelope.py); the pan plate',
'     sits on a 1 m pedestal, as uta.urdf places it 1 m above the world. Link masses are',
'     uta.urdf\'s (the 1000 kg pan-plate placeholder replaced by 8 kg); inertias are those of',
'     our envelope shapes. The SR4000 (65 × 65 × 68 mm, 470 g) looks forward and 55° down. -->',
'<robot name="meka">',
'  <material name="silver"><color rgba="0.75 0.75 0.78 1"/></material>',
'  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>',
'  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>',
'  <material name="pad"><color rgba="0.2 0.2 0.25 1"/></material>',
box_link('base_link', 60.0, [((0,0,0.5),(0.35,0.35,1.0),(0,0,0))], material='dark'),
box_link('panplate', 8.0, [env((-0.22,-0.095,0),(0.095,0.095,0.103))], material='silver'),
box_link('torso', 4.411, [env((-0.088,-0.114,-0.069),(0.088,0.114,0.051))], material='silver'),
box_link('mid', 4.934, [env((-0.057,-0.12,-0.057),(0.057,0.12,0.197))], material='silver'),
box_link('upper', 6.534, [env((-0.073,-0.109,-0.051),(0.073,0.109,0.297))], material='silver'),
joint('base_joint', 'fixed', 'base_link', 'panplate', (0,0,1)),
joint('m3joint_mt3_j0', 'revolute', 'panplate', 'torso', (0,0,0.1678), axis=(0,0,1), lim=(-2.09439510239, 2.09439510239, 0.436332312999, 25, 1), damping=2),
joint('m3joint_mt3_j1', 'revolute', 'torso', 'mid', axis=(0,1,0), lim=(-0.205835230801, 0.930146870379, 0.174532925199, 200, 0.5), damping=5),
joint('m3joint_slave_mt3_j2', 'revolute', 'mid', 'upper', (0,0,0.1397), axis=(0,1,0), lim=(-0.205835230801, 0.930146870379, 0.174532925199, 200, 0.5), damping=5, mimic='m3joint_mt3_j1'),
'  <!-- A2R3 right arm -->',
shapes_link('shoulderupper_RIGHT', 2.031, ENV['shoulderupper_RIGHT']),
shapes_link('shoulderpitch_RIGHT', 0.566, ENV['shoulderpitch_RIGHT']),
shapes_link('bicep_RIGHT', 2.296, ENV['bicep_RIGHT']),
shapes_link('elbowclevis_RIGHT', 0.223, ENV['elbowclevis_RIGHT']),
shapes_link('wrist_RIGHT', 1.468, ENV['wrist_RIGHT']),
box_link('w_differential_RIGHT', 0.278, [((0,0,0),(0.01+2*envelope.PAD,)*3,(0,0,0))], material='dark'),
shapes_link('handmount_RIGHT', 0.093, ENV['handmount_RIGHT'], material='dark'),
shapes_link('palm', 0.663, ENV['palm']),
joint('m3joint_ma10_j0', 'revolute', 'upper', 'shoulderupper_RIGHT', (0,-0.18465,0.2337), axis=(0,-1,0), lim=(-1.3962634016, 3.49065850399, 0.523598775598, 40, 2), damping=0.5),
joint('m3joint_ma10_j1', 'revolute', 'shoulderupper_RIGHT', 'shoulderpitch_RIGHT', axis=(-1,0,0), lim=(-0.418879020479, 2.61799387799, 0.523598775598, 40, 2), damping=0.5),
joint('m3joint_ma10_j2', 'revolute', 'shoulderpitch_RIGHT', 'bicep_RIGHT', (0,-0.03175,-0.27857), axis=(0,0,-1), lim=(-1.4835298642, 1.4835298642, 0.872664625997, 20, 3), damping=0.3),
joint('m3joint_ma10_j3', 'revolute', 'bicep_RIGHT', 'elbowclevis_RIGHT', (0.00502,0,0), axis=(0,-1,0), lim=(-0.00486908464063, 2.31810267927, 0.872664625997, 20, 3), damping=0.3),
joint('m3joint_ma10_j4', 'revolute', 'elbowclevis_RIGHT', 'wrist_RIGHT', (0,0,-0.27747), axis=(0,0,-1), lim=(-0.862192650485, 4.00378530407, 2.61799387799, 4, 8), damping=0.05),
joint('m3joint_ma10_j5', 'revolute', 'wrist_RIGHT', 'w_differential_RIGHT', axis=(0,-1,0), lim=(-1.02677719895, 1.02677719895, 0.698131700798, 8, 3), damping=0.05),
joint('m3joint_ma10_j6', 'revolute', 'w_differential_RIGHT', 'handmount_RIGHT', axis=(-1,0,0), lim=(-1.0471975512, 1.0471975512, 0.698131700798, 8, 3), damping=0.05),
joint('palm_joint', 'fixed', 'handmount_RIGHT', 'palm', (0,0,-0.04414)),
'  <!-- Simple hand: two fingers below the palm sliding along ±y, 0–100 mm opening. Closed',
'       (opening 0) they are the real H2 hand\'s index, ring and pinky fingers held straight:',
'       the left finger envelopes the index and half the ring finger, the right one the pinky and',
'       the other half; the palm also envelopes the thumb, straight as at zero. -->',
shapes_link('hand_finger_left', 0.05, ENV['hand_finger_left'], mu=1.0, material='pad'),
shapes_link('hand_finger_right', 0.05, ENV['hand_finger_right'], mu=1.0, material='pad'),
empty_link('hand_tcp', 'between the fingers, 3 cm above their tips (17.2 cm below the palm frame)'),
joint('hand_finger_left_joint', 'prismatic', 'palm', 'hand_finger_left', (0,0,-0.117), axis=(0,1,0), lim=(0.0, 0.05, 0.1, 20, 1), damping=1),
joint('hand_finger_right_joint', 'prismatic', 'palm', 'hand_finger_right', (0,0,-0.117), axis=(0,-1,0), lim=(0.0, 0.05, 0.1, 20, 1), damping=1, mimic='hand_finger_left_joint'),
joint('palm-hand_tcp', 'fixed', 'palm', 'hand_tcp', (0,0,-0.172)),
'  <!-- Calibration marker for the ToF-to-robot calibration: a matte white sphere (30 mm',
'       radius) on the back of the palm (its +x side), where the trunk camera sees it when the',
'       hand is held out over the belt. The calib_marker frame is the sphere\'s centre. -->',
sphere_link('calib_marker', 0.02, 0.03),
joint('palm-calib_marker', 'fixed', 'palm', 'calib_marker', (0.095,0,-0.06)),
'  <!-- S2R1 head -->',
box_link('neck_tilt', 0.94, [env((-0.036,-0.033,-0.032),(0.032,0.033,0.102))], material='dark'),
box_link('neck_roll', 0.409, [((0,0,0),(0.03,0.03,0.03),(0,0,0))], material='dark'),
box_link('neck_yaw', 0.496, [((0,0,0),(0.03,0.03,0.03),(0,0,0))], material='dark'),
box_link('head_shell', 3.178, [env((-0.134,-0.142,-0.1),(0.17,0.144,0.166))], material='silver'),
box_link('eye_tilt', 0.05, [((0,0,0),(0.02,0.02,0.02),(0,0,0))], material='dark'),
box_link('right_eye', 0.05, [env((-0.006,-0.024,-0.022),(0.022,0.024,0.025))], material='dark'),
box_link('left_eye', 0.05, [env((-0.006,-0.024,-0.022),(0.022,0.024,0.025))], material='dark'),
joint('m3joint_ms2_j0', 'revolute', 'upper', 'neck_tilt', (0,0,0.31155), axis=(0,-1,0), lim=(-0.698131700798, 0.261799387799, 0.349065850399, 100, 1), damping=1),
joint('m3joint_ms2_j1', 'revolute', 'neck_tilt', 'neck_roll', (0,0,0.13849), axis=(0,0,1), lim=(-1.41230297742, 1.41214589779, 1.308996939, 100, 4), damping=0.5),
joint('m3joint_ms2_j2', 'revolute', 'neck_roll', 'neck_yaw', axis=(-1,0,0), lim=(-0.260752190248, 0.260752190248, 0.872664625997, 100, 3), damping=0.5),
joint('m3joint_ms2_j3', 'revolute', 'neck_yaw', 'head_shell', axis=(0,-1,0), lim=(-0.123429684701, 0.647028460299, 0.872664625997, 100, 3), damping=0.5),
joint('m3joint_ms2_j4', 'revolute', 'head_shell', 'eye_tilt', (0.12508,0,0), axis=(0,-1,0), lim=(-0.610690705273, 0.610690705273, 27.9252680319, 100, 100), damping=0.01),
joint('m3joint_ms2_j5', 'revolute', 'eye_tilt', 'right_eye', (0,-0.053,0), axis=(0,0,1), lim=(-0.597077137107, 0.597129496985, 27.9252680319, 100, 100), damping=0.01),
joint('m3joint_ms2_j6', 'revolute', 'eye_tilt', 'left_eye', (0,0.053,0), axis=(0,0,1), lim=(-0.6129596333, 0.613046899763, 27.9252680319, 100, 100), damping=0.01),
'  <!-- SwissRanger SR4000 on the front of the trunk; the optical frame follows the OpenCV',
'       convention (z along the optical axis, x right, y down). -->',
box_link('sr4000_link', 0.47, [((0,0,0),(0.068,0.065,0.065),(0,0,0))], material='dark'),
empty_link('sr4000_optical_frame'),
joint('upper-sr4000', 'fixed', 'upper', 'sr4000_link', (0.115,0,0.25), rpy=(0,55*d2r,0)),
joint('sr4000-optical', 'fixed', 'sr4000_link', 'sr4000_optical_frame', (0.034,0,0), rpy=(-math.pi/2,0,-math.pi/2)),
'</robot>', '']
open('meka/meka.urdf','w').write('\n'.join(mk))
for name, desc in (('kr16','KUKA KR 16-2 with a parallel-jaw gripper, for celltwin'),('meka','Meka T2/A2/S2 humanoid torso with an SR4000, for celltwin')):
    open(f'{name}/package.xml','w').write(f'''<?xml version="1.0"?>
<package format="3">
  <name>celltwin_{name}</name>
  <version>0.0.0</version>
  <description>{desc}: written from published kinematic facts, geometry of our own.</description>
  <maintainer email="dev@celltwin.invalid">celltwin</maintainer>
  <license>MIT OR Apache-2.0</license>
</package>
''')
