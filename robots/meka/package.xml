<?xml version="1.0"?>
<package format="3">
  <name>celltwin_meka</name>
  <version>0.0.0</version>
  <description>Meka T2/A2/S2 humanoid torso with an SR4000, for celltwin: written from published kinematic facts, geometry of our own.</description>
  <maintainer email="dev@celltwin.invalid">celltwin</maintainer>
  <license>MIT OR Apache-2.0</license>
</package>
