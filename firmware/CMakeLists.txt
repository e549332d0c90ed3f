# firmware: core, ports
