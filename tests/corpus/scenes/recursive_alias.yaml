name: alias
grains: &g {n: 200, model: [*g]}
container: {width: 20, hole: 8}
