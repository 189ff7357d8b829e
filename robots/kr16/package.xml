<?xml version="1.0"?>
<package format="3">
  <name>celltwin_kr16</name>
  <version>0.0.0</version>
  <description>KUKA KR 16-2 with a parallel-jaw gripper, for celltwin: written from published kinematic facts, geometry of our own.</description>
  <maintainer email="dev@celltwin.invalid">celltwin</maintainer>
  <license>MIT OR Apache-2.0</license>
</package>
