# DIST-Hand-like robot hand (handmimic.robot.disthand generates the MJCF).
# Angles in degrees. Joint limits here are the safety limits the mapping, the
# client and the server enforce; they must lie inside the MJCF joint ranges.
name: disthand
mjcf: disthand.xml
base_body: hand_base          # its frame is the hand frame (see docs/protocol.md)
joints:
  - {name: thumb_rot, min: 0,   max: 95}
  - {name: thumb_abd, min: -20, max: 45}
  - {name: thumb_mcp, min: -10, max: 80}
  - {name: thumb_ip,  min: -10, max: 90}
  - {name: index_abd, min: -20, max: 20}
  - {name: index_mcp, min: -10, max: 90}
  - {name: index_pip, min: 0,   max: 100}
  - {name: index_dip, min: 0,   max: 85}
  - {name: middle_abd, min: -20, max: 20}
  - {name: middle_mcp, min: -10, max: 90}
  - {name: middle_pip, min: 0,   max: 100}
  - {name: middle_dip, min: 0,   max: 85}
  - {name: ring_abd, min: -20, max: 20}
  - {name: ring_mcp, min: -10, max: 90}
  - {name: ring_pip, min: 0,   max: 100}
  - {name: ring_dip, min: 0,   max: 85}
fingertips:                   # finger -> MJCF site at the centre of the distal cap
  thumb: thumb_tip
  index: index_tip
  middle: middle_tip
  ring: ring_tip
poses:                        # named postures; joints not listed are 0
  open: {}
  closed:                     # power grasp of a glass (paper fig. 7)
    thumb_rot: 90
    thumb_abd: 0
    thumb_mcp: 60
    thumb_ip: 60
    index_mcp: 80
    index_pip: 90
    index_dip: 70
    middle_mcp: 80
    middle_pip: 90
    middle_dip: 70
    ring_mcp: 80
    ring_pip: 90
    ring_dip: 70
# Human-to-robot mapping (paper §4.1): robot = offset + gain * sum(weight * human).
# Human joints use DESIGN.md's names; the DIST-Hand follows the human hand one to one.
mapping:
  thumb_rot:  {from: {thumb_tm_fe: 1.0}}
  thumb_abd:  {from: {thumb_mcp_aa: 1.0}}
  thumb_mcp:  {from: {thumb_mcp_fe: 1.0}}
  thumb_ip:   {from: {thumb_ip_fe: 1.0}}
  index_abd:  {from: {index_mcp_aa: 1.0}}
  index_mcp:  {from: {index_mcp_fe: 1.0}}
  index_pip:  {from: {index_pip_fe: 1.0}, gain: 0.909}   # 110 deg human -> 100 deg robot
  index_dip:  {from: {index_dip_fe: 1.0}, gain: 0.944}   # 90 -> 85
  middle_abd: {from: {middle_mcp_aa: 1.0}}
  middle_mcp: {from: {middle_mcp_fe: 1.0}}
  middle_pip: {from: {middle_pip_fe: 1.0}, gain: 0.909}
  middle_dip: {from: {middle_dip_fe: 1.0}, gain: 0.944}
  ring_abd:   {from: {ring_mcp_aa: 1.0}}
  ring_mcp:   {from: {ring_mcp_fe: 1.0}}
  ring_pip:   {from: {ring_pip_fe: 1.0}, gain: 0.909}
  ring_dip:   {from: {ring_dip_fe: 1.0}, gain: 0.944}
