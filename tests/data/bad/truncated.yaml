{goal: {position: [40.0, 40.0]}, iterations: 50, name: bad, obstacles: [{position: [
        20.0, 18.0]}, {position: [30.0, 25.0], radius: 1.0}], robots: