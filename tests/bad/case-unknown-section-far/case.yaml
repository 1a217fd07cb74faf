name: tiny
controller: {gain: 3}
