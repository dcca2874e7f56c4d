# The default scenario on five containers (docker/scenario.yaml): base runs the launcher, the
# monitor and the leader; robot<i> runs robot i's plant and agent (formation join). From the
# repository's top:
#
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit
#   FORMATION_NETEM="delay 20ms 5ms loss 1%" docker compose -f docker/compose.yaml up
#   FORMATION_DISCOVERY=server docker compose -f docker/compose.yaml up   (large N: discovery
#       through a Fast DDS discovery server, which is the base container's launcher)
#
# The run directory appears in docker/runs/ (the launcher's), each robot's part of it in
# docker/runs/<run>@robot<i>/. FORMATION_NETEM applies tc netem to each robot's eth0 (NET_ADMIN;
# the host kernel needs sch_netem). More robots: a service and a hosts entry each.
name: formation

x-formation: &formation
  build: {context: .., dockerfile: docker/Dockerfile}
  image: formation:latest
  cap_add: [NET_ADMIN]
  volumes: ["./runs:/runs"]

x-env: &env
  FORMATION_DOMAIN: "42"
  FORMATION_LAUNCHER: 172.28.0.10
  FORMATION_SCENARIO: /formation/docker/scenario.yaml
  FORMATION_OUT: /runs
  FORMATION_DISCOVERY: "${FORMATION_DISCOVERY:-}"

services:
  base:
    <<: *formation
    command: ["launcher", "--mode", "realtime", "--match-timeout", "300"]
    environment: {<<: *env, FORMATION_ADDRESS: 172.28.0.10}
    networks: {formation: {ipv4_address: 172.28.0.10}}
  robot0:
    <<: *formation
    command: ["join"]
    environment: {<<: *env, FORMATION_ADDRESS: 172.28.0.20, FORMATION_NETEM: "${FORMATION_NETEM:-}"}
    networks: {formation: {ipv4_address: 172.28.0.20}}
  robot1:
    <<: *formation
    command: ["join"]
    environment: {<<: *env, FORMATION_ADDRESS: 172.28.0.21, FORMATION_NETEM: "${FORMATION_NETEM:-}"}
    networks: {formation: {ipv4_address: 172.28.0.21}}
  robot2:
    <<: *formation
    command: ["join"]
    environment: {<<: *env, FORMATION_ADDRESS: 172.28.0.22, FORMATION_NETEM: "${FORMATION_NETEM:-}"}
    networks: {formation: {ipv4_address: 172.28.0.22}}
  robot3:
    <<: *formation
    command: ["join"]
    environment: {<<: *env, FORMATION_ADDRESS: 172.28.0.23, FORMATION_NETEM: "${FORMATION_NETEM:-}"}
    networks: {formation: {ipv4_address: 172.28.0.23}}

networks:
  formation:
    driver: bridge
    ipam:
      config: [{subnet: 172.28.0.0/24}]
