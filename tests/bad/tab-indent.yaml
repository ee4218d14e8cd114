hetform: 1
name: t
agents:
	A: {sensing: distance}
edges: []
