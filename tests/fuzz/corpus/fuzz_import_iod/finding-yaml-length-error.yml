%YAML:1.
       e:e
       :